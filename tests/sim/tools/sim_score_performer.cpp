#include "sim_score_performer.hpp"

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace emask::sim::tools {

namespace {

using drivers::Status;
using drivers::StatusCode;
namespace fs = std::filesystem;

// The frame number of a render named frame_NNNNN.png, or -1.
int render_number(const fs::path& path) {
    const std::string name = path.filename().string();
    if (name.size() < 11 || name.rfind("frame_", 0) != 0 || path.extension() != ".png") return -1;
    const std::string digits = name.substr(6, name.size() - 10);
    if (digits.empty() || digits.size() > 9) return -1;
    for (char c : digits)
        if (!std::isdigit(static_cast<unsigned char>(c))) return -1;
    return std::stoi(digits);
}

std::string numbered(int frame) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.png", frame);
    return name;
}

}  // namespace

drivers::Expected<std::size_t> write_performer_inputs(const std::map<int, std::vector<TrackSpot>>& tracks,
                                                      const std::map<int, LiveFrame>& frames,
                                                      const TruthByTime& truth, const std::string& warped_dir,
                                                      const std::string& out_dir, int max_frames) {
    std::error_code ec;
    std::map<int, fs::path> renders;
    for (const auto& entry : fs::directory_iterator(warped_dir, ec)) {
        const int n = render_number(entry.path());
        if (n >= 0) renders[n] = fs::absolute(entry.path());
    }
    if (ec) return Status(StatusCode::kNotFound, "cannot list the warped renders in " + warped_dir);
    struct Pick {
        int frame;
        const LiveFrame* live;
        const ScoredTruthFrame* truth;
        const fs::path* render;
    };
    std::vector<Pick> picks;
    for (const auto& [frame, render] : renders) {
        const auto live = frames.find(frame);
        if (live == frames.end() || tracks.count(frame) == 0) continue;
        const auto t = truth.find(live->second.mid_exposure_us);
        if (t == truth.end()) continue;
        picks.push_back({frame, &live->second, &t->second, &render});
    }
    if (picks.empty())
        return Status(
            StatusCode::kNotFound,
            "no render in " + warped_dir + " (frame_NNNNN.png) belongs to a tracks.csv frame with truth");
    if (max_frames > 0 && picks.size() > static_cast<std::size_t>(max_frames)) {
        std::vector<Pick> spread;
        for (int i = 0; i < max_frames; ++i)
            spread.push_back(
                picks[static_cast<std::size_t>(i) * picks.size() / static_cast<std::size_t>(max_frames)]);
        picks = std::move(spread);
    }
    const fs::path out(out_dir);
    fs::remove_all(out / "warped", ec);
    fs::create_directories(out / "warped", ec);
    if (ec)
        return Status(StatusCode::kIo, "cannot create " + (out / "warped").string() + ": " + ec.message());
    std::ofstream times(out / "times.csv");
    std::ofstream subset(out / "tracks.csv");
    times.precision(12);
    subset.precision(10);
    times << "frame,performance_time_s,angle_rad,frame_seq,mid_exposure_us\n";
    subset << "frame,id,x,y,state\n";
    for (std::size_t i = 0; i < picks.size(); ++i) {
        const Pick& p = picks[i];
        times << i << ',' << p.truth->performance_time_s << ',' << p.truth->angle_rad << ','
              << p.live->frame_seq << ',' << p.live->mid_exposure_us << '\n';
        for (const TrackSpot& s : tracks.at(p.frame))
            subset << i << ',' << s.id << ',' << s.x_px << ',' << s.y_px << ',' << s.state << '\n';
        fs::create_symlink(*p.render, out / "warped" / numbered(static_cast<int>(i)), ec);
        if (ec) return Status(StatusCode::kIo, "cannot link " + p.render->string() + ": " + ec.message());
    }
    times.flush();
    subset.flush();
    if (!times || !subset)
        return Status(StatusCode::kIo, "cannot write times.csv / tracks.csv in " + out_dir);
    return picks.size();
}

}  // namespace emask::sim::tools
