// The operator's seed file for `emask track --init`: a header `id,x,y`, then
// one seed per line (id 0..65535, x and y in pixels, (0,0) = centre of the
// top-left pixel). Blank lines are skipped; CRLF line ends are accepted.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "emask/tracker/tracker.hpp"

namespace emask::host {

struct SeedCsv {
    std::vector<tracker::Seed> seeds;
    std::vector<int> lines;  // the line number of each seed, for messages
    std::string error;       // empty on success; else one line naming the file, line and problem
    bool ok() const { return error.empty(); }
};

// Never throws. Errors: unreadable file, missing/wrong header, wrong field
// count, a non-numeric / out-of-range id, a non-finite coordinate, a
// duplicate id (naming both lines), no seeds at all.
SeedCsv parse_seed_csv(std::string_view text, const std::string& name);
SeedCsv read_seed_csv(const std::string& path);

}  // namespace emask::host
