#include "emask/protocol/hid/blob_chunk.hpp"

#include <algorithm>
#include <optional>

#include "wire.hpp"

namespace emask::protocol::hid {
namespace {

using detail::get;
using detail::put;

// Offsets (docs/protocol.md §1.9).
constexpr std::size_t kBlobId = 1;
constexpr std::size_t kOffset = 3;
constexpr std::size_t kLength = 7;
constexpr std::size_t kData = 9;
static_assert(kData == kBlobChunkHeaderBytes);

std::optional<DecodeError> check(std::uint32_t offset, std::uint16_t length, ReportSize size) {
    if (length > blob_data_capacity(size)) return fail(ErrorCode::kInconsistent, "BlobChunk.length", kLength);
    if (std::uint64_t{offset} + length > (std::uint64_t{1} << 32)) {
        return fail(ErrorCode::kInconsistent, "BlobChunk.offset", kOffset);
    }
    return std::nullopt;
}

}  // namespace

bool operator==(const BlobChunk& a, const BlobChunk& b) noexcept {
    return a.blob_id == b.blob_id && a.offset == b.offset && a.length == b.length &&
           std::equal(a.data.begin(), a.data.begin() + a.length, b.data.begin());
}

Result<BlobChunk> decode_blob_chunk(ByteSpan report) {
    const auto size = detail::check_report(report, ReportId::kBlobChunk, "BlobChunk", "BlobChunk.report_id");
    if (!size) return size.error();

    BlobChunk c;
    c.blob_id = get<std::uint16_t>(report, kBlobId);
    c.offset = get<std::uint32_t>(report, kOffset);
    c.length = get<std::uint16_t>(report, kLength);
    if (auto e = check(c.offset, c.length, *size)) return *e;
    const ByteSpan data = report.subspan(kData, c.length);
    std::copy(data.begin(), data.end(), c.data.begin());

    const std::size_t pad = detail::first_nonzero(report, kData + c.length);
    if (pad != report.size()) return fail(ErrorCode::kBadMagic, "BlobChunk.padding", pad);
    return c;
}

Result<std::size_t> encode(const BlobChunk& c, MutableByteSpan report) {
    const auto size = detail::begin_report(report, ReportId::kBlobChunk, "BlobChunk");
    if (!size) return size.error();
    if (auto e = check(c.offset, c.length, *size)) return *e;
    put<std::uint16_t>(report, kBlobId, c.blob_id);
    put<std::uint32_t>(report, kOffset, c.offset);
    put<std::uint16_t>(report, kLength, c.length);
    std::copy_n(c.data.begin(), c.length, report.begin() + kData);
    return report.size();
}

}  // namespace emask::protocol::hid
