#include "live_inputs.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace emask::e2e {
namespace {

namespace fs = std::filesystem;
using drivers::Status;
using drivers::StatusCode;

// The map settings of the demo (scripts/demo-head-model) at the live rate;
// the landmarks file supplies the [layout] table.
constexpr const char* kMapHead =
    R"(# emask warp map for the e2e scenarios (docs/host-warp.md), at the live rate.
fps = 60

[defaults]
exaggeration = 1.0

[lost]
policy = "decay"
time_constant_s = 0.5
ramp_s = 0.2

)";

Status run(const std::string& command) {
    const int rc = std::system((command + " >" + "/dev/null 2>&1").c_str());
    if (rc != 0) return Status(StatusCode::kIo, "'" + command + "' failed (" + std::to_string(rc) + ")");
    return Status::ok();
}

std::string read_text_file(const fs::path& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

}  // namespace

drivers::Expected<LiveInputs> live_inputs() {
    const std::string head_tool = EMASK_SIM_HEAD_BINARY;
    const std::string perf_tool = EMASK_SIM_PERFORMANCE_BINARY;
    if (head_tool.empty() || perf_tool.empty())
        return Status(StatusCode::kInvalidArgument, "emask-sim-head / emask-sim-performance not built");
    const fs::path dir = fs::path(EMASK_E2E_WORK_DIR) / "live-inputs";
    LiveInputs in{(dir / "head.cyb").string(), (dir / "head.png").string(), (dir / "map.toml").string()};
    std::error_code ec;
    if (fs::exists(in.model, ec) && fs::exists(in.texture, ec) && fs::exists(in.map, ec)) return in;

    // Made in a private folder and renamed into place, so a run that was
    // interrupted half way never leaves a half-made set behind.
    const fs::path tmp = fs::path(EMASK_E2E_WORK_DIR) / ("live-inputs.tmp." + std::to_string(::getpid()));
    fs::remove_all(tmp, ec);
    fs::create_directories(tmp, ec);
    if (ec) return Status(StatusCode::kIo, tmp.string() + ": " + ec.message());
    if (Status s = run(head_tool + " --out " + (tmp / "head.cyb").string() + " --texture " +
                       (tmp / "head.png").string() + " --columns 256 --rows 128 --clean");
        !s)
        return s;
    if (Status s = run(perf_tool + " --out " + (tmp / "performance").string() + " --frames 1"); !s) return s;
    const std::string landmarks = read_text_file(tmp / "performance" / "landmarks.toml");
    if (landmarks.find("[layout]") == std::string::npos)
        return Status(StatusCode::kIo, "emask-sim-performance wrote no [layout] in landmarks.toml");
    std::ofstream(tmp / "map.toml") << kMapHead << landmarks;
    fs::remove_all(dir, ec);
    fs::rename(tmp, dir, ec);
    if (ec)
        return Status(StatusCode::kIo,
                      "renaming " + tmp.string() + " to " + dir.string() + ": " + ec.message());
    return in;
}

std::vector<std::string> track_live_args(const LiveInputs& in, const std::string& out_dir,
                                         double duration_s) {
    char duration[32];
    std::snprintf(duration, sizeof duration, "%g", duration_s);
    return {"track",     "--live", "--model", in.model, "--texture",    in.texture,
            "--map",     in.map,   "--out",   out_dir,  "--duration-s", duration,
            "--rate-hz", "60",     "--auto",  "64",     "--json"};
}

}  // namespace emask::e2e
