// emask-sim-map: the warp map (map.toml) for the simulated appliance's
// tracking camera, for `emask track --live` and the demo (docs/host-live.md).
//
//   emask-sim-map --out map.toml [--data DIR] [--performance NAME] [--fps 60]
//                 [--fit similarity|affine] [--width W --height H --px-per-mm K --distance-mm D]
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "performance_writer.hpp"
#include "sim_map.hpp"

int main(int argc, char** argv) {
    namespace tools = emask::sim::tools;
    CLI::App app{"Write the warp map for the simulated appliance's tracking camera"};
    tools::SimMapOptions opt;
    opt.data_dir = EMASK_SIM_DATA_DIR;
    opt.performance = "dao";
    opt.camera = tools::appliance_camera();
    std::string out;
    std::string fit = "similarity";
    std::uint32_t width = opt.camera.width_px;
    std::uint32_t height = opt.camera.height_px;
    double px_per_mm = opt.camera.focal_px / opt.camera.distance_mm;
    double distance_mm = opt.camera.distance_mm;
    app.add_option("--out", out, "The map file to write")->required();
    app.add_option("--data", opt.data_dir, "Subject folder (\"\" = the procedural head)");
    app.add_option("--performance", opt.performance, "Recording in the subject folder");
    app.add_option("--fps", opt.fps, "Frame rate of the tracks")->check(CLI::Range(0.1, 10000.0));
    app.add_option("--fit", fit, "Layout fit: similarity | affine")
        ->check(CLI::IsMember({"similarity", "affine"}));
    app.add_option("--width", width, "Frame width, px")->check(CLI::Range(16U, 8192U));
    app.add_option("--height", height, "Frame height, px")->check(CLI::Range(16U, 8192U));
    app.add_option("--px-per-mm", px_per_mm, "Scale at the axis")->check(CLI::Range(0.01, 100.0));
    app.add_option("--distance-mm", distance_mm, "Camera to axis")->check(CLI::Range(200.0, 100000.0));
    CLI11_PARSE(app, argc, argv);
    opt.fit =
        fit == "affine" ? emask::host::warp::LayoutFit::kAffine : emask::host::warp::LayoutFit::kSimilarity;
    opt.camera.width_px = width;
    opt.camera.height_px = height;
    opt.camera.distance_mm = distance_mm;
    opt.camera.focal_px = px_per_mm * distance_mm;
    opt.camera.cx_px = (width - 1) / 2.0;
    opt.camera.cy_px = (height - 1) / 2.0;
    auto map = tools::sim_map(opt);
    if (!map) {
        std::cerr << "emask-sim-map: " << map.status().message() << "\n";
        return 1;
    }
    if (auto e = emask::host::warp::write_map(out, *map)) {
        std::cerr << "emask-sim-map: " << e->message() << "\n";
        return 1;
    }
    std::cout << "wrote " << out << " (" << map->layout->landmarks.size() << " landmarks)\n";
    return 0;
}
