#include "emask/protocol/hid/report.hpp"

namespace emask::protocol::hid {

Result<ReportId> peek_report_id(ByteSpan report) {
    if (!report_size_for_length(report.size())) return fail(ErrorCode::kWrongLength, "Report", report.size());
    const ReportSpec* spec = find_report_spec(report[0]);
    if (spec == nullptr) return fail(ErrorCode::kUnknownReport, "Report.id", 0);
    return spec->id;
}

}  // namespace emask::protocol::hid
