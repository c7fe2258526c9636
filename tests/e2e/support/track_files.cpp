#include "track_files.hpp"

#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "csv_table.hpp"

namespace emask::e2e {
namespace {

using drivers::Status;
using drivers::StatusCode;
using firmware::daemon::testing::CsvTable;

drivers::Expected<CsvTable> read_table(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return Status(StatusCode::kNotFound, path + ": no such file");
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    auto t = firmware::daemon::testing::parse_csv(ss.str());
    if (!t) return Status(t.status().code(), path + ": " + t.status().message());
    return t;
}

// Column indices by name; an error names the first one missing.
drivers::Expected<std::vector<int>> columns(
    const CsvTable& t, const std::string& path,
    std::initializer_list<std::initializer_list<std::string_view>> names) {
    std::vector<int> out;
    for (const auto& alternatives : names) {
        const int c = t.column(alternatives);
        if (c < 0)
            return Status(StatusCode::kProtocol, path + ": no column " + std::string(*alternatives.begin()));
        out.push_back(c);
    }
    return out;
}

bool to_int(const std::string& s, std::int64_t& v) {
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool to_double(const std::string& s, double& v) {
    try {
        std::size_t used = 0;
        v = std::stod(s, &used);
        return used == s.size();
    } catch (...) {
        return false;
    }
}

Status bad_row(const std::string& path, std::size_t row) {
    return Status(StatusCode::kProtocol, path + ": data row " + std::to_string(row + 1) + " does not parse");
}

drivers::Expected<std::map<std::int64_t, TrackedFrame>> read_tracks(
    const std::string& path, std::initializer_list<std::initializer_list<std::string_view>> names,
    bool with_time) {
    auto t = read_table(path);
    if (!t) return t.status();
    auto c = columns(*t, path, names);
    if (!c) return c.status();
    const std::vector<int>& col = *c;
    std::map<std::int64_t, TrackedFrame> frames;
    for (std::size_t i = 0; i < t->rows.size(); ++i) {
        const auto& row = t->rows[i];
        std::int64_t frame = 0, id = 0, mid = 0;
        TrackedSpot spot;
        if (!to_int(row[col[0]], frame) || !to_int(row[col[1]], id) || !to_double(row[col[2]], spot.x_px) ||
            !to_double(row[col[3]], spot.y_px))
            return bad_row(path, i);
        if (with_time && !to_int(row[col[5]], mid)) return bad_row(path, i);
        spot.id = static_cast<std::uint32_t>(id);
        spot.state = row[col[4]];
        TrackedFrame& f = frames[frame];
        f.mid_exposure_us = mid;
        f.spots[spot.id] = spot;
    }
    return frames;
}

}  // namespace

drivers::Expected<std::vector<LatencyRow>> read_latency_csv(const std::string& path) {
    auto t = read_table(path);
    if (!t) return t.status();
    auto c = columns(*t, path, {{"frame_seq"}, {"mid_exposure_us"}, {"received_us"}, {"warped_us"}});
    if (!c) return c.status();
    const std::vector<int>& col = *c;
    std::vector<LatencyRow> out;
    for (std::size_t i = 0; i < t->rows.size(); ++i) {
        const auto& row = t->rows[i];
        std::int64_t seq = 0;
        LatencyRow r;
        if (!to_int(row[col[0]], seq) || !to_int(row[col[1]], r.mid_exposure_us) ||
            !to_int(row[col[2]], r.received_us) || !to_int(row[col[3]], r.warped_us))
            return bad_row(path, i);
        r.frame_seq = static_cast<std::uint32_t>(seq);
        out.push_back(r);
    }
    return out;
}

drivers::Expected<std::map<std::int64_t, TrackedFrame>> read_host_tracks_csv(const std::string& path) {
    return read_tracks(path, {{"frame"}, {"id"}, {"x"}, {"y"}, {"state"}}, false);
}

drivers::Expected<std::map<std::int64_t, TrackedFrame>> read_device_tracks_csv(const std::string& path) {
    return read_tracks(path, {{"frame_seq"}, {"spot_id"}, {"x_px"}, {"y_px"}, {"state"}, {"mid_exposure_us"}},
                       true);
}

}  // namespace emask::e2e
