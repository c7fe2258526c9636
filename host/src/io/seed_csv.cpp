#include "io/seed_csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace emask::host {

namespace {

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
    return s;
}

std::vector<std::string_view> split(std::string_view line) {
    std::vector<std::string_view> out;
    std::size_t start = 0;
    for (;;) {
        const std::size_t comma = line.find(',', start);
        out.push_back(trim(
            line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
        if (comma == std::string_view::npos) break;
        start = comma + 1;
    }
    return out;
}

bool parse_double(std::string_view s, double& v) {
    if (s.empty()) return false;
    if (s.front() == '+') s.remove_prefix(1);
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc{} && end == s.data() + s.size();
}

}  // namespace

SeedCsv parse_seed_csv(std::string_view text, const std::string& name) {
    SeedCsv out;
    auto fail = [&](int line, const std::string& what) {
        out.seeds.clear();
        out.lines.clear();
        out.error = name + ":" + std::to_string(line) + ": " + what;
        return out;
    };
    std::map<unsigned, int> first_line;
    bool header = false;
    int line_no = 0;
    int last_text_line = 1;
    std::size_t pos = 0;
    while (pos <= text.size()) {
        const std::size_t nl = text.find('\n', pos);
        const std::string_view raw =
            text.substr(pos, nl == std::string_view::npos ? std::string_view::npos : nl - pos);
        pos = nl == std::string_view::npos ? text.size() + 1 : nl + 1;
        ++line_no;
        const std::string_view line = trim(raw);
        if (line.empty()) continue;
        last_text_line = line_no;
        const auto f = split(line);
        if (!header) {
            if (f.size() != 3 || f[0] != "id" || f[1] != "x" || f[2] != "y")
                return fail(line_no, "expected the header 'id,x,y', got '" + std::string(line) + "'");
            header = true;
            continue;
        }
        if (f.size() != 3)
            return fail(line_no, "expected 3 fields (id,x,y), got " + std::to_string(f.size()));
        unsigned id = 0;
        const auto [end, ec] = std::from_chars(f[0].data(), f[0].data() + f[0].size(), id);
        if (f[0].empty() || ec != std::errc{} || end != f[0].data() + f[0].size() || id > 65535)
            return fail(line_no, "id '" + std::string(f[0]) + "' is not an integer in 0..65535");
        double x = 0, y = 0;
        if (!parse_double(f[1], x) || !std::isfinite(x))
            return fail(line_no, "x '" + std::string(f[1]) + "' is not a finite number");
        if (!parse_double(f[2], y) || !std::isfinite(y))
            return fail(line_no, "y '" + std::string(f[2]) + "' is not a finite number");
        const auto [it, inserted] = first_line.emplace(id, line_no);
        if (!inserted)
            return fail(line_no, "duplicate seed id " + std::to_string(id) + " (first on line " +
                                     std::to_string(it->second) + ")");
        out.seeds.push_back({static_cast<std::uint16_t>(id), x, y});
        out.lines.push_back(line_no);
    }
    if (!header) return fail(1, "empty file: expected the header 'id,x,y'");
    if (out.seeds.empty()) return fail(last_text_line, "no seeds after the header");
    return out;
}

SeedCsv read_seed_csv(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        SeedCsv out;
        out.error = path + ": cannot open the seed file";
        return out;
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    return parse_seed_csv(ss.str(), path);
}

}  // namespace emask::host
