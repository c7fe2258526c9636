#include "sim_score_tracking.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

namespace emask::sim::tools {

namespace {

using drivers::Status;
using drivers::StatusCode;
namespace dt = firmware::daemon::testing;

template <typename T>
bool parse_number(const std::string& field, T& out) {
    const char* end = field.data() + field.size();
    auto [ptr, ec] = std::from_chars(field.data(), end, out);
    return ec == std::errc() && ptr == end;
}

Status bad_line(const char* file, std::size_t row, const std::string& what) {
    // +2: the header is line 1, rows start at line 2.
    return {StatusCode::kProtocol, std::string(file) + " line " + std::to_string(row + 2) + ": " + what};
}

bool measured(const std::string& state) { return state == "tracked" || state == "reacquired"; }

}  // namespace

drivers::Expected<TruthByTime> read_truth_by_time(const std::string& truth_dir) {
    const std::string path = truth_dir + "/frames.jsonl";
    std::ifstream in(path, std::ios::binary);
    if (!in) return Status(StatusCode::kNotFound, "no truth file " + path);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    TruthByTime out;
    std::size_t line_no = 0;
    for (std::size_t at = 0; at < text.size();) {
        const std::size_t nl = text.find('\n', at);
        if (nl == std::string::npos) break;  // being written
        ++line_no;
        const std::string line = text.substr(at, nl - at);
        at = nl + 1;
        if (line.empty()) continue;
        auto frame = dt::parse_truth_frame(line);
        if (!frame)
            return Status(StatusCode::kProtocol,
                          path + " line " + std::to_string(line_no) + ": " + frame.status().message());
        // parse_truth_frame keeps what the daemon tests need; the re-render
        // also needs where the performance was and the exact angle.
        const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
        ScoredTruthFrame f;
        f.frame = std::move(*frame);
        f.performance_time_s = j.value("performance_time_s", 0.0);
        f.angle_rad = j.value("angle_rad", f.frame.angle_deg * M_PI / 180.0);
        const auto key = static_cast<std::int64_t>(f.frame.reported_mid_exposure_us);
        out[key] = std::move(f);
    }
    return out;
}

drivers::Expected<std::map<int, LiveFrame>> read_live_frames(const std::string& latency_csv_text,
                                                             FrameKey key) {
    auto table = dt::parse_csv(latency_csv_text);
    if (!table) return Status(StatusCode::kProtocol, "latency.csv: " + table.status().message());
    const int seq_col = table->column({"frame_seq"});
    const int mid_col = table->column({"mid_exposure_us"});
    if (seq_col < 0 || mid_col < 0)
        return Status(StatusCode::kProtocol, "latency.csv: needs the columns frame_seq and mid_exposure_us");
    const int frame_col = table->column({"frame"});
    std::map<int, LiveFrame> out;
    std::uint32_t first_seq = 0;
    for (std::size_t r = 0; r < table->rows.size(); ++r) {
        const auto& row = table->rows[r];
        LiveFrame f;
        if (!parse_number(row[static_cast<std::size_t>(seq_col)], f.frame_seq) ||
            !parse_number(row[static_cast<std::size_t>(mid_col)], f.mid_exposure_us))
            return bad_line("latency.csv", r, "frame_seq and mid_exposure_us must be integers");
        if (r == 0) first_seq = f.frame_seq;
        int frame = 0;
        if (frame_col >= 0) {
            if (!parse_number(row[static_cast<std::size_t>(frame_col)], frame))
                return bad_line("latency.csv", r, "frame must be an integer");
        } else if (key == FrameKey::kIndex) {
            frame = static_cast<int>(r);
        } else if (key == FrameKey::kSeq) {
            frame = static_cast<int>(f.frame_seq);
        } else {
            frame = static_cast<int>(f.frame_seq - first_seq);  // unsigned: wraps like the sequence
        }
        out[frame] = f;
    }
    return out;
}

drivers::Expected<std::map<int, std::vector<TrackSpot>>> read_track_spots(
    const std::string& tracks_csv_text) {
    auto table = dt::parse_csv(tracks_csv_text);
    if (!table) return Status(StatusCode::kProtocol, "tracks.csv: " + table.status().message());
    const int frame_col = table->column({"frame"});
    const int id_col = table->column({"id"});
    const int x_col = table->column({"x"});
    const int y_col = table->column({"y"});
    const int state_col = table->column({"state"});
    if (frame_col < 0 || id_col < 0 || x_col < 0 || y_col < 0 || state_col < 0)
        return Status(StatusCode::kProtocol, "tracks.csv: needs the columns frame,id,x,y,state");
    std::map<int, std::vector<TrackSpot>> out;
    for (std::size_t r = 0; r < table->rows.size(); ++r) {
        const auto& row = table->rows[r];
        int frame = 0;
        TrackSpot s;
        if (!parse_number(row[static_cast<std::size_t>(frame_col)], frame) ||
            !parse_number(row[static_cast<std::size_t>(id_col)], s.id) ||
            !parse_number(row[static_cast<std::size_t>(x_col)], s.x_px) ||
            !parse_number(row[static_cast<std::size_t>(y_col)], s.y_px))
            return bad_line("tracks.csv", r, "frame and id must be integers, x and y numbers");
        s.state = row[static_cast<std::size_t>(state_col)];
        out[frame].push_back(std::move(s));
    }
    return out;
}

double quantile(std::vector<double> values, double p) {
    if (values.empty()) return 0;
    std::sort(values.begin(), values.end());
    const double at = std::clamp(p, 0.0, 1.0) * static_cast<double>(values.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(at));
    const std::size_t hi = std::min(lo + 1, values.size() - 1);
    return values[lo] + (values[hi] - values[lo]) * (at - static_cast<double>(lo));
}

TrackingScore score_tracking(const std::map<int, std::vector<TrackSpot>>& tracks,
                             const std::map<int, LiveFrame>& frames, const TruthByTime& truth,
                             const TrackingScoreOptions& options) {
    TrackingScore score;
    std::vector<double> errors_px;
    for (const auto& entry : tracks) {
        ++score.frames;
        const auto live = frames.find(entry.first);
        if (live == frames.end()) continue;
        const auto found = truth.find(live->second.mid_exposure_us);
        if (found == truth.end()) continue;
        const dt::TruthFrame& t = found->second.frame;
        ++score.frames_matched;
        if (static_cast<std::uint32_t>(t.seq) != live->second.frame_seq) ++score.seq_mismatches;
        std::set<int> covered;
        for (const dt::TruthDot& d : t.dots) score.visible_dots += d.visible ? 1 : 0;
        for (const TrackSpot& s : entry.second) {
            if (!measured(s.state)) continue;
            ++score.spots_measured;
            double best = std::numeric_limits<double>::infinity();
            int best_id = -1;
            for (const dt::TruthDot& d : t.dots) {
                if (!d.visible) continue;
                const double e = std::hypot(s.x_px - d.x_px, s.y_px - d.y_px);
                if (e < best) {
                    best = e;
                    best_id = d.id;
                }
            }
            if (best_id < 0 || best > options.match_radius_px) continue;
            ++score.spots_matched;
            covered.insert(best_id);
            errors_px.push_back(best);
        }
        score.dots_covered += covered.size();
    }
    if (!errors_px.empty()) {
        double sum_sq = 0;
        for (double e : errors_px) sum_sq += e * e;
        score.rms_px = std::sqrt(sum_sq / static_cast<double>(errors_px.size()));
        score.median_px = quantile(errors_px, 0.5);
        score.p95_px = quantile(errors_px, 0.95);
        score.max_px = *std::max_element(errors_px.begin(), errors_px.end());
    }
    if (score.spots_measured > 0)
        score.matched_fraction =
            static_cast<double>(score.spots_matched) / static_cast<double>(score.spots_measured);
    if (score.visible_dots > 0)
        score.coverage = static_cast<double>(score.dots_covered) / static_cast<double>(score.visible_dots);
    return score;
}

}  // namespace emask::sim::tools
