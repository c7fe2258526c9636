#include "demo_truth_model.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace emask::sim::tools {

namespace {

using drivers::Status;
using drivers::StatusCode;
namespace dt = firmware::daemon::testing;

constexpr double kQuantumMm = 0.01;

double median_band_radius(const dt::CylinderTruth& truth, double band_mm) {
    std::vector<float> radii;
    for (std::uint32_t r = 0; r < truth.rows; ++r) {
        const double y = truth.y_top_mm - r * truth.y_step_mm;
        if (std::abs(y) >= band_mm) continue;
        for (std::uint32_t c = 0; c < truth.columns; ++c) {
            const float v = truth.radius_mm[static_cast<std::size_t>(r) * truth.columns + c];
            if (v > 0) radii.push_back(v);
        }
    }
    if (radii.empty()) return 0;
    std::nth_element(radii.begin(), radii.begin() + static_cast<std::ptrdiff_t>(radii.size() / 2),
                     radii.end());
    return radii[radii.size() / 2];
}

// Bilinear at fractional truth row `tr` and column `tc` (θ wraps), over the
// valid neighbours only.
float sample(const dt::CylinderTruth& truth, double tr, double tc) {
    const double r0 = std::floor(tr);
    const double c0 = std::floor(tc);
    const double fr = tr - r0;
    const double fc = tc - c0;
    double sum = 0;
    double weight = 0;
    for (int dr = 0; dr < 2; ++dr) {
        const long row = static_cast<long>(r0) + dr;
        if (row < 0 || row >= static_cast<long>(truth.rows)) continue;
        for (int dc = 0; dc < 2; ++dc) {
            const long n = static_cast<long>(truth.columns);
            const long col = ((static_cast<long>(c0) + dc) % n + n) % n;
            const double w = (dr ? fr : 1 - fr) * (dc ? fc : 1 - fc);
            const float v =
                truth
                    .radius_mm[static_cast<std::size_t>(row) * truth.columns + static_cast<std::size_t>(col)];
            if (v > 0) {
                sum += w * v;
                weight += w;
            }
        }
    }
    return weight >= 0.5 ? static_cast<float>(sum / weight) : 0.0F;
}

}  // namespace

drivers::Expected<TruthModel> truth_model(const dt::CylinderTruth& truth, const TruthModelOptions& options) {
    if (options.columns < 8 || options.columns > 8192)
        return Status(StatusCode::kInvalidArgument, "columns must be 8..8192");
    if (options.rows < 8 || options.rows > 8192)
        return Status(StatusCode::kInvalidArgument, "rows must be 8..8192");
    if (options.panorama_rows < 1)
        return Status(StatusCode::kInvalidArgument, "panorama rows must be positive");
    if (!(options.camera.focal_px > 0) || !(options.camera.distance_mm > 0))
        return Status(StatusCode::kInvalidArgument,
                      "the camera's focal length and distance must be positive");
    if (truth.columns == 0 || truth.rows == 0 || !(truth.y_step_mm > 0))
        return Status(StatusCode::kInvalidArgument, "the truth cylinder is empty");
    TruthModel m;
    m.columns = options.columns;
    m.rows = options.rows;
    m.reference_radius_mm =
        options.reference_radius_mm > 0 ? options.reference_radius_mm : median_band_radius(truth, 60.0);
    if (!(m.reference_radius_mm > 0) || m.reference_radius_mm >= options.camera.distance_mm)
        return Status(StatusCode::kInvalidArgument,
                      "no reference radius: the truth has no surface within 60 mm of the camera's height");
    const double s = (options.camera.distance_mm - m.reference_radius_mm) / options.camera.focal_px;
    m.y_top_mm = options.camera.cy_px * s;
    m.y_step_mm = s * options.panorama_rows / options.rows;
    m.radius_mm.assign(static_cast<std::size_t>(m.rows) * static_cast<std::size_t>(m.columns), 0.0F);
    std::size_t valid = 0;
    for (int r = 0; r < m.rows; ++r) {
        const double y = m.y_top_mm - r * m.y_step_mm;
        const double tr = (truth.y_top_mm - y) / truth.y_step_mm;
        for (int c = 0; c < m.columns; ++c) {
            const double tc = static_cast<double>(c) * truth.columns / m.columns;
            const float v = sample(truth, tr, tc);
            m.radius_mm[static_cast<std::size_t>(r) * static_cast<std::size_t>(m.columns) +
                        static_cast<std::size_t>(c)] = v;
            valid += v > 0 ? 1 : 0;
        }
    }
    m.valid_fraction = static_cast<double>(valid) / static_cast<double>(m.radius_mm.size());
    return m;
}

drivers::Status write_model_directory(const TruthModel& model, const std::string& dir) {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return {StatusCode::kIo, "cannot create " + dir + ": " + ec.message()};
    cv::Mat image(model.rows, model.columns, CV_16UC1);
    for (int r = 0; r < model.rows; ++r)
        for (int c = 0; c < model.columns; ++c) {
            const float v =
                model.radius_mm[static_cast<std::size_t>(r) * static_cast<std::size_t>(model.columns) +
                                static_cast<std::size_t>(c)];
            image.at<std::uint16_t>(r, c) =
                static_cast<std::uint16_t>(std::clamp(std::lround(v / kQuantumMm), 0L, 65535L));
        }
    const std::string png = dir + "/range.png";
    bool ok = false;
    try {
        ok = cv::imwrite(png, image);
    } catch (const cv::Exception&) {
        ok = false;
    }
    if (!ok) return {StatusCode::kIo, "cannot write " + png};
    const nlohmann::json sidecar{
        {"format", "emask-range-image"},
        {"format_version", 1},
        {"image", "range.png"},
        {"encoding", "png16"},
        {"rows", model.rows},
        {"columns", model.columns},
        {"y_top_mm", model.y_top_mm},
        {"y_step_mm", model.y_step_mm},
        {"radius_unit", "mm"},
        {"radius_quantum_mm", kQuantumMm},
        {"radius_offset_mm", 0.0},
        {"void_value", 0},
        {"radius_formula", "radius_mm = radius_offset_mm + value * radius_quantum_mm; 0 = void"},
        {"conventions",
         "emask-sim truth R(theta, Y) resampled so that the slit camera's panorama rows are the "
         "texture rows (reference radius " +
             std::to_string(model.reference_radius_mm) + " mm)"}};
    std::ofstream out(png + ".json");
    out << sidecar.dump(2) << "\n";
    out.flush();
    if (!out) return {StatusCode::kIo, "cannot write " + png + ".json"};
    return Status::ok();
}

}  // namespace emask::sim::tools
