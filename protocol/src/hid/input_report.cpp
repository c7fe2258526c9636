#include "emask/protocol/hid/input_report.hpp"

#include <utility>

namespace emask::protocol::hid {
namespace {

template <typename T>
Result<InputReport> wrap(Result<T> decoded) {
    if (!decoded) return decoded.error();
    return InputReport{std::move(decoded).value()};
}

}  // namespace

Result<InputReport> decode_input_report(ByteSpan report) {
    const auto id = peek_report_id(report);
    if (!id) return id.error();
    switch (*id) {
        case ReportId::kCentroidFrame: return wrap(decode_centroid_frame(report));
        case ReportId::kStatus: return wrap(decode_status(report));
        case ReportId::kReply: return wrap(decode_reply(report));
        case ReportId::kBlobChunk: return wrap(decode_blob_chunk(report));
        case ReportId::kCommand: break;  // an output report: never sent by the device
    }
    return fail(ErrorCode::kUnknownReport, "Report.id", 0);
}

Result<std::size_t> encode(const InputReport& report, MutableByteSpan out) {
    return std::visit([&](const auto& r) { return encode(r, out); }, report);
}

}  // namespace emask::protocol::hid
