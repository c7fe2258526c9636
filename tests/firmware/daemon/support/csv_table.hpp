// A small CSV reader for the files a session holds (tracks.csv,
// angles.csv): a header line, then rows of plain comma-separated fields (no
// quoting: the daemon writes none).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "emask/drivers/status.hpp"

namespace emask::firmware::daemon::testing {

struct CsvTable {
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;

    // Index of the first of `names` that is a header field, or -1.
    int column(std::initializer_list<std::string_view> names) const;
};

// Errors: kProtocol naming the line ("line 7: 4 fields, the header has 9").
// Empty lines and a trailing CR are ignored.
drivers::Expected<CsvTable> parse_csv(std::string_view text);

}  // namespace emask::firmware::daemon::testing
