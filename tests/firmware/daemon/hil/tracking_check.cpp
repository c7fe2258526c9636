#include "tracking_check.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "emask/protocol/hid/coordinates.hpp"

namespace emask::firmware::daemon::testing {
namespace {

namespace ph = protocol::hid;

constexpr double kMatchPx = 2.0;
// A dot that shows again must be measured on its old id within this many frames.
constexpr std::size_t kReacquireFrames = 30;

bool measured(ph::SpotState s) { return s == ph::SpotState::kTracked || s == ph::SpotState::kReacquired; }

double dist(const ph::SpotRecord& s, const TruthDot& d) {
    return std::hypot(ph::q10_to_px(s.x_q10_px) - d.x_px, ph::q10_to_px(s.y_q10_px) - d.y_px);
}

const ph::SpotRecord* spot_with_id(const AssembledFrame& f, std::uint16_t id) {
    for (const ph::SpotRecord& s : f.spots)
        if (s.id == id) return &s;
    return nullptr;
}

}  // namespace

TrackingAccuracy check_against_truth(const std::vector<AssembledFrame>& frames,
                                     const std::vector<TruthFrame>& truth) {
    TrackingAccuracy a;
    a.frames = frames.size();
    std::map<std::uint64_t, const TruthFrame*> by_time;
    for (const TruthFrame& t : truth) by_time[t.reported_mid_exposure_us] = &t;

    struct Pair {
        const AssembledFrame* frame;
        const TruthFrame* truth;
    };
    std::vector<Pair> pairs;
    std::vector<double> errors;
    std::map<int, std::map<std::uint16_t, int>> votes;  // truth dot -> track id -> frames matched
    std::map<int, std::size_t> visible_count, matched_count;
    for (const AssembledFrame& f : frames) {
        const auto it = by_time.find(f.header.timestamp_us);
        if (it == by_time.end()) continue;
        ++a.frames_matched;
        if (static_cast<std::uint32_t>(it->second->seq) != f.header.frame_seq) ++a.seq_mismatches;
        pairs.push_back({&f, it->second});
        for (const TruthDot& d : it->second->dots) {
            if (!d.visible) continue;
            ++a.visible_dots;
            ++visible_count[d.id];
            const ph::SpotRecord* best = nullptr;
            double best_d = kMatchPx;
            for (const ph::SpotRecord& s : f.spots)
                if (measured(s.state) && dist(s, d) <= best_d) {
                    best = &s;
                    best_d = dist(s, d);
                }
            if (best == nullptr) continue;
            ++a.dots_matched;
            ++matched_count[d.id];
            errors.push_back(best_d);
            ++votes[d.id][best->id];
        }
    }
    if (!errors.empty()) {
        std::sort(errors.begin(), errors.end());
        a.median_error_px = errors[errors.size() / 2];
        a.p95_error_px = errors[errors.size() * 95 / 100];
    }

    for (const auto& [dot, n] : visible_count) {
        if (votes.count(dot) == 0) {
            ++a.untracked_dot_ids;
            continue;
        }
        ++a.tracked_dot_ids;
        a.tracked_visible += n;
        a.tracked_matched += matched_count[dot];
    }

    // Blinks: follow each dot's track (the id it matched most) through the
    // frames where the truth says the dot is hidden.
    std::ostringstream detail;
    for (const auto& vote : votes) {
        // Named copies, not a structured binding: clang 14 cannot capture one in a lambda.
        const auto dot = vote.first;
        const auto& ids = vote.second;
        const auto track = std::max_element(ids.begin(), ids.end(), [](const auto& x, const auto& y) {
                               return x.second < y.second;
                           })->first;
        auto visible_at = [&](std::size_t i) {
            for (const TruthDot& d : pairs[i].truth->dots)
                if (d.id == dot) return d.visible;
            return false;
        };
        for (std::size_t i = 1; i < pairs.size(); ++i) {
            if (visible_at(i) || !visible_at(i - 1)) continue;
            std::size_t end = i;
            while (end < pairs.size() && !visible_at(end)) ++end;
            // A blink needs its end and room after it to see the dot come back.
            if (end + kReacquireFrames > pairs.size() || end - i < 2) {
                i = end;
                continue;
            }
            ++a.blinks;
            bool lost = false;
            for (std::size_t k = i; k < end; ++k) {
                const ph::SpotRecord* s = spot_with_id(*pairs[k].frame, track);
                lost |= s != nullptr &&
                        (s->state == ph::SpotState::kLost || s->state == ph::SpotState::kPredicted);
            }
            bool back = false;
            bool other_id = false;
            std::ostringstream after;
            for (std::size_t k = end; k < std::min(pairs.size(), end + kReacquireFrames) && !back; ++k) {
                const ph::SpotRecord* s = spot_with_id(*pairs[k].frame, track);
                const TruthDot* d = nullptr;
                for (const TruthDot& t : pairs[k].truth->dots)
                    if (t.id == dot) d = &t;
                if (d != nullptr && d->visible)
                    for (const ph::SpotRecord& o : pairs[k].frame->spots)
                        other_id |= o.id != track && measured(o.state) && dist(o, *d) <= kMatchPx / 4;
                if (s == nullptr || d == nullptr) {
                    after << " -";
                    continue;
                }
                after << " " << ph::to_string(s->state)[0] << (d->visible ? "" : "(hidden)") << "@"
                      << dist(*s, *d);
                if (measured(s->state) && d->visible && dist(*s, *d) <= kMatchPx) back = true;
            }
            a.blinks_reported_lost += lost ? 1 : 0;
            a.blinks_reacquired += back ? 1 : 0;
            a.blinks_new_id += other_id && !back ? 1 : 0;
            detail << "dot " << dot << " (track " << track << "): hidden " << end - i << " frames from seq "
                   << pairs[i].frame->header.frame_seq << ", lost " << lost << ", back " << back;
            if (!back) detail << " (after:" << after.str() << ")";
            detail << "; ";
            i = end;
        }
    }
    a.blink_detail = detail.str();
    return a;
}

drivers::Expected<RecordedTracks> check_recorded_tracks(const std::string& csv,
                                                        const std::vector<AssembledFrame>& streamed) {
    auto table = parse_csv(csv);
    if (!table) return drivers::Status(table.status().code(), "tracks.csv: " + table.status().message());
    const int seq_c = table->column({"frame_seq"});
    const int t_c = table->column({"mid_exposure_us"});
    const int id_c = table->column({"spot_id"});
    const int state_c = table->column({"state"});
    const int x_c = table->column({"x_px"});
    const int y_c = table->column({"y_px"});
    for (int c : {seq_c, t_c, id_c, state_c, x_c, y_c})
        if (c < 0)
            return drivers::Status(
                drivers::StatusCode::kProtocol,
                "tracks.csv: header lacks a needed column (frame_seq, mid_exposure_us, spot_id, "
                "state, x_px, y_px)");
    struct Row {
        std::string state;
        double x, y;
    };
    std::map<std::pair<std::uint64_t, int>, Row> rows;  // (mid-exposure, spot id)
    RecordedTracks r;
    try {
        for (const auto& row : table->rows) {
            const auto t = std::stoull(row[static_cast<std::size_t>(t_c)]);
            r.frame_seqs.insert(std::stoull(row[static_cast<std::size_t>(seq_c)]));
            if (r.mid_exposure_us.empty() || r.mid_exposure_us.back() != t) r.mid_exposure_us.push_back(t);
            rows[{t, std::stoi(row[static_cast<std::size_t>(id_c)])}] = {
                row[static_cast<std::size_t>(state_c)], std::stod(row[static_cast<std::size_t>(x_c)]),
                std::stod(row[static_cast<std::size_t>(y_c)])};
        }
    } catch (const std::exception& e) {
        return drivers::Status(drivers::StatusCode::kProtocol,
                               std::string("tracks.csv: a number: ") + e.what());
    }
    r.rows = table->rows.size();
    for (const AssembledFrame& f : streamed) {
        if (f.spots.empty()) continue;
        if (r.frame_seqs.count(f.header.frame_seq) == 0) {
            ++r.streamed_frames_missing;
            if (r.first_problem.empty())
                r.first_problem = "frame " + std::to_string(f.header.frame_seq) + " not recorded";
            continue;
        }
        for (const ph::SpotRecord& s : f.spots) {
            const auto it = rows.find({f.header.timestamp_us, s.id});
            const bool same = it != rows.end() && it->second.state == ph::to_string(s.state) &&
                              std::abs(it->second.x - ph::q10_to_px(s.x_q10_px)) <= 1e-3 &&
                              std::abs(it->second.y - ph::q10_to_px(s.y_q10_px)) <= 1e-3;
            if (same) continue;
            ++r.spot_mismatches;
            if (r.first_problem.empty())
                r.first_problem =
                    "frame " + std::to_string(f.header.frame_seq) + " spot " + std::to_string(s.id) +
                    (it == rows.end() ? ": no row" : ": state/position differ (" + it->second.state + ")");
        }
    }
    return r;
}

}  // namespace emask::firmware::daemon::testing
