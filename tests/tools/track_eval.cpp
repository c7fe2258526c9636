// emask-track-eval: scores a tracks.csv (frame,id,x,y,state,intensity) from
// `emask track` against a truth.csv (frame,id,x,y,visible).
//
//   emask-track-eval --tracks tracks.csv --truth truth.csv [--max-rms PX]
//
// Prints RMS error and bias over the measurements (states tracked and
// reacquired on frames where the spot is visible), how many hidden frames were
// reported lost, how many re-appearances were reported reacquired under the
// same id, visible frames reported lost, and id swaps (a measurement nearer to
// another spot's truth than to its own). Exits 1 when a limit is exceeded or
// on any swap, 2 on unreadable input.
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

namespace {

struct TruthRow {
    double x = 0, y = 0;
    bool visible = false;
};
struct TrackRow {
    double x = 0, y = 0;
    std::string state;
};
using Key = std::pair<int, int>;  // frame, id

std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    return out;
}

bool read_csv(const std::string& path, const std::string& header, std::size_t columns,
              std::vector<std::vector<std::string>>& rows) {
    std::ifstream in(path);
    if (!in) {
        std::cerr << "emask-track-eval: cannot read " << path << "\n";
        return false;
    }
    std::string line;
    if (!std::getline(in, line) || line != header) {
        std::cerr << "emask-track-eval: " << path << " line 1: expected header '" << header << "'\n";
        return false;
    }
    int number = 1;
    while (std::getline(in, line)) {
        ++number;
        if (line.empty()) continue;
        auto cells = split(line);
        if (cells.size() != columns) {
            std::cerr << "emask-track-eval: " << path << " line " << number << ": expected " << columns
                      << " columns\n";
            return false;
        }
        rows.push_back(std::move(cells));
    }
    return true;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Score tracker output against ground truth"};
    std::string tracks_path, truth_path;
    double max_rms = -1.0;
    app.add_option("--tracks", tracks_path, "tracks.csv from emask track")->required();
    app.add_option("--truth", truth_path, "truth.csv from the generator")->required();
    app.add_option("--max-rms", max_rms, "Fail when the RMS error exceeds this, px");
    CLI11_PARSE(app, argc, argv);

    std::vector<std::vector<std::string>> truth_rows, track_rows;
    if (!read_csv(truth_path, "frame,id,x,y,visible", 5, truth_rows)) return 2;
    if (!read_csv(tracks_path, "frame,id,x,y,state,intensity", 6, track_rows)) return 2;

    std::map<Key, TruthRow> truth;
    std::map<int, std::vector<std::pair<int, TruthRow>>> truth_by_frame;
    std::map<Key, TrackRow> tracks;
    try {
        for (const auto& r : truth_rows) {
            const Key k{std::stoi(r[0]), std::stoi(r[1])};
            TruthRow t{std::stod(r[2]), std::stod(r[3]), r[4] == "1"};
            truth[k] = t;
            truth_by_frame[k.first].emplace_back(k.second, t);
        }
        for (const auto& r : track_rows)
            tracks[{std::stoi(r[0]), std::stoi(r[1])}] = {std::stod(r[2]), std::stod(r[3]), r[4]};
    } catch (const std::exception&) {
        std::cerr << "emask-track-eval: a number in the CSV files does not parse\n";
        return 2;
    }

    double sum_sq = 0, sum_dx = 0, sum_dy = 0;
    long measured = 0, hidden = 0, hidden_lost = 0, visible_lost = 0, swaps = 0, missing = 0;
    long reappear = 0, reacquired_ok = 0;
    for (const auto& [key, t] : truth) {
        auto it = tracks.find(key);
        if (it == tracks.end()) {
            ++missing;
            continue;
        }
        const TrackRow& r = it->second;
        if (!t.visible) {
            ++hidden;
            if (r.state == "lost") ++hidden_lost;
            continue;
        }
        const auto prev = truth.find({key.first - 1, key.second});
        if (prev != truth.end() && !prev->second.visible) {
            ++reappear;
            if (r.state == "reacquired") ++reacquired_ok;
        }
        if (r.state == "lost") {
            ++visible_lost;
            continue;
        }
        const double dx = r.x - t.x, dy = r.y - t.y;
        const double own = dx * dx + dy * dy;
        for (const auto& [other_id, other] : truth_by_frame[key.first]) {
            if (other_id == key.second || !other.visible) continue;
            const double ox = r.x - other.x, oy = r.y - other.y;
            if (ox * ox + oy * oy < own) {
                ++swaps;
                break;
            }
        }
        sum_sq += own;
        sum_dx += dx;
        sum_dy += dy;
        ++measured;
    }
    const double rms = measured ? std::sqrt(sum_sq / static_cast<double>(measured)) : 0.0;
    std::cout << "measurements:            " << measured << "\n"
              << "rms_error_px:            " << rms << "\n"
              << "bias_px:                 " << (measured ? sum_dx / measured : 0.0) << ", "
              << (measured ? sum_dy / measured : 0.0) << "\n"
              << "hidden_frames_lost:      " << hidden_lost << " of " << hidden << "\n"
              << "reappearances_reacquired:" << ' ' << reacquired_ok << " of " << reappear << "\n"
              << "visible_frames_lost:     " << visible_lost << "\n"
              << "id_swaps:                " << swaps << "\n"
              << "rows_missing:            " << missing << "\n";
    bool ok = swaps == 0 && missing == 0 && hidden_lost == hidden && measured > 0;
    if (max_rms >= 0 && rms > max_rms) {
        std::cout << "FAIL: rms " << rms << " px exceeds " << max_rms << " px\n";
        ok = false;
    }
    return ok ? 0 : 1;
}
