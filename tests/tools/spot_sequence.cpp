// emask-spot-sequence: renders a synthetic tracking sequence with known truth
// for the demo and for trying the tracker by hand.
//
//   emask-spot-sequence --out DIR [--frames N] [--spots N] [--width W --height H]
//                       [--seed S] [--blink-every N]
//
// Writes DIR/frame_0000.png ... (8-bit), DIR/truth.csv (frame,id,x,y,visible)
// and DIR/init.csv (id,x,y: the first frame's positions displaced by up to
// 2 px, as an operator "touching the spot's near vicinity" would give them).
// The spots oscillate like facial features; every blink_every-th spot (the
// "eyelid" ones) vanishes for a few frames in the middle of the sequence.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include "emask/test_support/scene.hpp"

namespace ts = emask::test_support;

int main(int argc, char** argv) {
    CLI::App app{"Render a synthetic spot-tracking sequence with ground truth"};
    std::string out_dir;
    int frames = 60;
    int spots = 32;
    int width = 640;
    int height = 480;
    unsigned long long seed = 7;
    int blink_every = 8;
    app.add_option("--out", out_dir, "Output directory")->required();
    app.add_option("--frames", frames, "Number of frames")->check(CLI::Range(2, 100000));
    app.add_option("--spots", spots, "Number of spots")->check(CLI::Range(1, 1024));
    app.add_option("--width", width, "Frame width, px")->check(CLI::Range(64, 8192));
    app.add_option("--height", height, "Frame height, px")->check(CLI::Range(64, 8192));
    app.add_option("--seed", seed, "Random seed");
    app.add_option("--blink-every", blink_every, "Every N-th spot blinks (0 = none)")
        ->check(CLI::Range(0, 1024));
    CLI11_PARSE(app, argc, argv);

    try {
        ts::Scene scene;
        scene.width_px = width;
        scene.height_px = height;
        scene.frame_count = frames;
        scene.seed = seed;
        scene.sensor = ts::Sensor{8, 4.0, 3.0, 4.0, 255.0, true};
        scene.background = ts::Background{6.0, 0.004, 0.002};
        ts::Random rng(seed);
        const ts::GaussianSpot shape{1.6};
        scene.spots =
            ts::grid_of_spots(spots, width, height, 40, shape, ts::flux_for_peak(shape, 180.0), 3.0, rng);
        const int blink_first = frames / 2;
        const int blink_last = std::min(frames - 2, blink_first + 5);
        for (auto& spot : scene.spots) {
            spot.trajectory.amplitude_x_px = rng.uniform(0.5, 3.0);
            spot.trajectory.amplitude_y_px = rng.uniform(0.5, 4.0);
            spot.trajectory.period_frames = rng.uniform(20.0, 50.0);
            spot.trajectory.phase_x_rad = rng.uniform(0.0, 6.283);
            spot.trajectory.phase_y_rad = rng.uniform(0.0, 6.283);
            if (blink_every > 0 && spot.id % blink_every == 0)
                spot.hidden.push_back({blink_first, blink_last});
        }
        ts::SceneRenderer renderer(scene);

        std::filesystem::create_directories(out_dir);
        std::ofstream truth(std::filesystem::path(out_dir) / "truth.csv");
        std::ofstream init(std::filesystem::path(out_dir) / "init.csv");
        if (!truth || !init) {
            std::cerr << "emask-spot-sequence: cannot write into " << out_dir << "\n";
            return 1;
        }
        truth << "frame,id,x,y,visible\n";
        init << "id,x,y\n";
        char name[64];
        for (int f = 0; f < frames; ++f) {
            const ts::Frame frame = renderer.render(f);
            const cv::Mat image(frame.height_px, frame.width_px, CV_8UC1,
                                const_cast<std::uint8_t*>(frame.data8()),
                                static_cast<std::size_t>(frame.stride_bytes));
            std::snprintf(name, sizeof name, "frame_%04d.png", f);
            if (!cv::imwrite((std::filesystem::path(out_dir) / name).string(), image)) {
                std::cerr << "emask-spot-sequence: cannot write " << name << "\n";
                return 1;
            }
            for (const auto& t : frame.truth) {
                truth << f << ',' << t.id << ',' << t.x_px << ',' << t.y_px << ',' << (t.visible ? 1 : 0)
                      << '\n';
                if (f == 0) {
                    init << t.id << ',' << t.x_px + rng.uniform(-2.0, 2.0) << ','
                         << t.y_px + rng.uniform(-2.0, 2.0) << '\n';
                }
            }
        }
        std::cout << "wrote " << frames << " frames of " << spots << " spots (" << width << "x" << height
                  << "), truth.csv and init.csv to " << out_dir << "\n";
    } catch (const std::exception& e) {
        std::cerr << "emask-spot-sequence: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
