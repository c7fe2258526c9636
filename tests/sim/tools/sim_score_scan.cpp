#include "sim_score_scan.hpp"

#include <fstream>
#include <iterator>
#include <numbers>
#include <vector>

#include <toml++/toml.h>

#include "image.hpp"
#include "sim_truth.hpp"

namespace emask::sim::tools {

namespace {

using drivers::Status;
using drivers::StatusCode;
namespace dt = firmware::daemon::testing;

drivers::Expected<dt::Image8> read_png8(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Status(StatusCode::kNotFound, "cannot read " + path);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                          std::istreambuf_iterator<char>());
    auto image = dt::decode_png8(bytes);
    if (!image) return Status(StatusCode::kProtocol, path + ": " + image.status().message());
    return image;
}

}  // namespace

drivers::Expected<ScanScore> score_scan(const ScanScoreInputs& inputs) {
    auto panorama = read_png8(inputs.session_dir + "/panorama.png");
    if (!panorama) return panorama.status();
    std::vector<bool> filled;
    if (std::ifstream(inputs.session_dir + "/panorama_mask.png")) {
        auto mask = read_png8(inputs.session_dir + "/panorama_mask.png");
        if (!mask) return mask.status();
        if (mask->width != panorama->width)
            return Status(StatusCode::kProtocol,
                          inputs.session_dir + "/panorama_mask.png: " + std::to_string(mask->width) +
                              " columns, the panorama has " + std::to_string(panorama->width));
        filled = dt::filled_columns(*mask);
    }
    auto truth = dt::read_cylinder_truth(inputs.truth_dir);
    if (!truth) return truth.status();
    ScanScore score;
    score.columns = panorama->width;
    score.filled_columns = panorama->width;
    if (!filled.empty()) {
        score.filled_columns = 0;
        for (bool f : filled) score.filled_columns += f ? 1U : 0U;
    }
    score.comparison =
        dt::compare_panorama(*panorama, filled, *truth, inputs.camera, inputs.max_shift_columns);
    if (score.comparison.samples == 0)
        return Status(StatusCode::kProtocol, "no truth texel could be compared with " + inputs.session_dir +
                                                 "/panorama.png (empty mask, or a camera that sees nothing)");
    score.shift_deg = score.comparison.shift_columns * 360.0 / static_cast<double>(score.columns);
    score.shift_mm_at_100mm = score.shift_deg * std::numbers::pi / 180.0 * 100.0;
    return score;
}

drivers::Expected<dt::SlitCamera> slit_camera_from_board(const std::string& board_toml) {
    toml::table board;
    try {
        board = toml::parse_file(board_toml);
    } catch (const toml::parse_error& e) {
        return Status(StatusCode::kNotFound, board_toml + ": " + std::string(e.description()));
    }
    const auto positive = [&](const char* key, double& out) -> Status {
        const std::optional<double> v = board["calibration"][key].value<double>();
        if (!v || !(*v > 0))
            return {StatusCode::kInvalidArgument,
                    board_toml + ": [calibration]." + key + " missing or not a positive number"};
        out = *v;
        return Status::ok();
    };
    double px_per_mm = 0;
    dt::SlitCamera camera;
    if (auto st = positive("px_per_mm", px_per_mm); !st) return st;
    if (auto st = positive("camera_distance_mm", camera.distance_mm); !st) return st;
    if (auto st = positive("principal_y_px", camera.cy_px); !st) return st;
    camera.focal_px = px_per_mm * camera.distance_mm;
    return camera;
}

}  // namespace emask::sim::tools
