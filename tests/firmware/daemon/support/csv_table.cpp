#include "csv_table.hpp"

namespace emask::firmware::daemon::testing {
namespace {

std::vector<std::string> split_fields(std::string_view line) {
    std::vector<std::string> out;
    std::size_t at = 0;
    for (;;) {
        const std::size_t comma = line.find(',', at);
        out.emplace_back(
            line.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at));
        if (comma == std::string_view::npos) return out;
        at = comma + 1;
    }
}

}  // namespace

int CsvTable::column(std::initializer_list<std::string_view> names) const {
    for (std::string_view name : names)
        for (std::size_t i = 0; i < header.size(); ++i)
            if (header[i] == name) return static_cast<int>(i);
    return -1;
}

drivers::Expected<CsvTable> parse_csv(std::string_view text) {
    CsvTable t;
    std::size_t line_no = 0;
    for (std::size_t at = 0; at < text.size();) {
        std::size_t nl = text.find('\n', at);
        if (nl == std::string_view::npos) nl = text.size();
        std::string_view line = text.substr(at, nl - at);
        at = nl + 1;
        ++line_no;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        if (line.empty()) continue;
        auto fields = split_fields(line);
        if (t.header.empty()) {
            t.header = std::move(fields);
            continue;
        }
        if (fields.size() != t.header.size())
            return drivers::Status(drivers::StatusCode::kProtocol,
                                   "line " + std::to_string(line_no) + ": " + std::to_string(fields.size()) +
                                       " fields, the header has " + std::to_string(t.header.size()));
        t.rows.push_back(std::move(fields));
    }
    if (t.header.empty()) return drivers::Status(drivers::StatusCode::kProtocol, "no header line");
    return t;
}

}  // namespace emask::firmware::daemon::testing
