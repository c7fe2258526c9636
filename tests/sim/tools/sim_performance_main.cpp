// emask-sim-performance: the tracking camera's view of the simulated
// performance, with seeds, truth and the warp map's landmark layout.
//
//   emask-sim-performance --out DIR [--frames N --fps 30 --start-s T]
//                         [--times times.csv] [--data DIR] [--performance dao] [--photo]
//                         [--width W --height H --px-per-mm K --distance-mm D]
//
// See performance_writer.hpp for the files written, docs/host-simtools.md.
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "performance_writer.hpp"

int main(int argc, char** argv) {
    namespace tools = emask::sim::tools;
    CLI::App app{"Render the simulated performance for emask track and emask warp"};
    tools::PerformanceOptions opt;
    opt.subject.data_dir = EMASK_SIM_DATA_DIR;
    opt.subject.performance = "dao";
    std::uint32_t width = opt.camera.width_px;
    std::uint32_t height = opt.camera.height_px;
    double px_per_mm = opt.camera.focal_px / opt.camera.distance_mm;
    double distance_mm = opt.camera.distance_mm;
    app.add_option("--out", opt.out_dir, "Output directory")->required();
    app.add_option("--frames", opt.frames, "Number of frames")->check(CLI::Range(1, 1000000));
    app.add_option("--fps", opt.fps, "Frame rate")->check(CLI::Range(0.1, 10000.0));
    app.add_option("--start-s", opt.start_s, "Performance time of frame 0, s")->check(CLI::Range(0.0, 1e6));
    std::string times_csv;
    app.add_option("--times", times_csv,
                   "CSV of the frames to render (performance_time_s, angle_rad per row), e.g. a live run's "
                   "from emask-sim-score performer; replaces --frames/--fps/--start-s");
    app.add_option("--gain", opt.analogue_gain, "Analogue gain (multiplier)")->check(CLI::Range(0.1, 64.0));
    app.add_option("--data", opt.subject.data_dir, "Subject folder (\"\" = the procedural head)");
    app.add_option("--performance", opt.subject.performance, "Recording in the subject folder");
    app.add_flag("--photo", opt.photo, "Also write photo/photo_NNNNN.png: RGB under the photo light");
    app.add_option("--exposure-us", opt.exposure_us, "Tracking exposure (coaxial light on)")
        ->check(CLI::Range(1U, 100000U));
    app.add_option("--width", width, "Frame width, px")->check(CLI::Range(16U, 8192U));
    app.add_option("--height", height, "Frame height, px")->check(CLI::Range(16U, 8192U));
    app.add_option("--px-per-mm", px_per_mm, "Scale at the axis (focal_px = px_per_mm x distance)")
        ->check(CLI::Range(0.01, 100.0));
    app.add_option("--distance-mm", distance_mm, "Camera to axis")->check(CLI::Range(200.0, 100000.0));
    CLI11_PARSE(app, argc, argv);

    if (!times_csv.empty()) {
        auto times = tools::read_frame_times(times_csv);
        if (!times) {
            std::cerr << "emask-sim-performance: --times: " << times.status().message() << "\n";
            return 2;
        }
        opt.times = std::move(*times);
    }
    opt.camera.width_px = width;
    opt.camera.height_px = height;
    opt.camera.distance_mm = distance_mm;
    opt.camera.focal_px = px_per_mm * distance_mm;
    opt.camera.cx_px = (width - 1) / 2.0;
    opt.camera.cy_px = (height - 1) / 2.0;
    auto summary = tools::write_performance(opt);
    if (!summary) {
        std::cerr << "emask-sim-performance: " << summary.status().message() << "\n";
        return 1;
    }
    for (const auto& missing : summary->missing_landmarks) {
        std::cerr << "emask-sim-performance: warning: landmark " << missing << " not found on this subject\n";
    }
    std::cout << "wrote " << summary->frames << " frames, " << summary->seeds << " seeds and "
              << summary->landmarks << " landmarks to " << opt.out_dir << "\n";
    return 0;
}
