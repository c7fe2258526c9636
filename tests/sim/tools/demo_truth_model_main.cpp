// emask-sim-truth-model: the head model's range from emask-sim's truth
// (cylinder_range.png + cylinder.json), resampled so that the panorama the
// appliance scans textures it in register (demo_truth_model.hpp,
// docs/demo.md).
//
//   emask-sim-truth-model --truth DIR --out MODEL_DIR [--board board.toml]
//                         [--columns 512 --rows 272] [--panorama-rows 1088]
//                         [--reference-radius-mm R]
//
// Exit codes: 0 ok, 1 a file could not be read or written, 2 bad arguments.
#include <cstdio>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "demo_truth_model.hpp"
#include "sim_score_scan.hpp"

int main(int argc, char** argv) {
    namespace tools = emask::sim::tools;
    CLI::App app{"Build a head model directory from the simulated world's cylindrical truth"};
    std::string truth_dir, out, board;
    tools::TruthModelOptions opt;
    app.add_option("--truth", truth_dir, "emask-sim's truth folder (cylinder.json, cylinder_range.png)")
        ->required();
    app.add_option("--out", out, "Model directory to write (range.png + range.png.json)")->required();
    app.add_option("--board", board, "Board file whose [calibration] gives the slit camera");
    app.add_option("--columns", opt.columns, "Columns over 360 deg")->check(CLI::Range(8, 8192));
    app.add_option("--rows", opt.rows, "Rows")->check(CLI::Range(8, 8192));
    app.add_option("--panorama-rows", opt.panorama_rows, "Rows of the panorama that will texture it")
        ->check(CLI::Range(1, 65536));
    app.add_option("--reference-radius-mm", opt.reference_radius_mm,
                   "Radius where texture and range register exactly (0: the truth's median)")
        ->check(CLI::Range(0.0, 10000.0));
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int rc = app.exit(e);
        return rc == 0 ? 0 : 2;
    }
    if (!board.empty()) {
        auto camera = tools::slit_camera_from_board(board);
        if (!camera) {
            std::cerr << "emask-sim-truth-model: " << camera.status().message() << "\n";
            return 2;
        }
        opt.camera = *camera;
    }
    auto truth = emask::firmware::daemon::testing::read_cylinder_truth(truth_dir);
    if (!truth) {
        std::cerr << "emask-sim-truth-model: " << truth.status().message() << "\n";
        return 1;
    }
    auto model = tools::truth_model(*truth, opt);
    if (!model) {
        std::cerr << "emask-sim-truth-model: " << model.status().message() << "\n";
        return 2;
    }
    if (auto st = tools::write_model_directory(*model, out); !st) {
        std::cerr << "emask-sim-truth-model: " << st.message() << "\n";
        return 1;
    }
    std::printf("wrote %s: %d x %d, Y %.2f .. %.2f mm (step %.4f mm), R_ref %.2f mm, %.1f %% valid\n",
                out.c_str(), model->columns, model->rows, model->y_top_mm,
                model->y_top_mm - (model->rows - 1) * model->y_step_mm, model->y_step_mm,
                model->reference_radius_mm, 100.0 * model->valid_fraction);
    return 0;
}
