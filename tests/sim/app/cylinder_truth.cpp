#include "cylinder_truth.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "emask/drivers/png.hpp"

namespace emask::sim::app {

drivers::Status write_cylinder_truth(const std::string& dir, const SubjectOptions& subject,
                                     std::uint32_t columns, std::uint32_t rows) {
    auto truth = cylindrical_truth(subject, columns, rows);
    if (!truth) return truth.status();
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return drivers::Status(drivers::StatusCode::kIo, "truth folder " + dir + ": " + ec.message());

    const drivers::PngImage rgb{truth->rgb.data(), truth->columns, truth->rows, truth->columns * 3,
                                drivers::PngPixel::kRgb8};
    if (drivers::Status s = drivers::write_png(dir + "/cylinder_rgb.png", rgb); !s) return s;

    std::vector<std::uint16_t> range(truth->radius_mm.size());
    std::transform(truth->radius_mm.begin(), truth->radius_mm.end(), range.begin(), [](float r_mm) {
        const double units = std::round(static_cast<double>(r_mm) / kRangeQuantumMm);
        return static_cast<std::uint16_t>(std::clamp(units, 0.0, 65535.0));
    });
    const drivers::PngImage range_png{reinterpret_cast<const std::uint8_t*>(range.data()), truth->columns,
                                      truth->rows, truth->columns * 2, drivers::PngPixel::kGray16};
    if (drivers::Status s = drivers::write_png(dir + "/cylinder_range.png", range_png); !s) return s;

    nlohmann::json j;
    j["columns"] = truth->columns;
    j["rows"] = truth->rows;
    j["y_top_mm"] = truth->y_top_mm;
    j["y_step_mm"] = truth->y_step_mm;
    j["range_quantum_mm"] = kRangeQuantumMm;
    j["subject"] = subject.data_dir.empty() ? std::string("procedural") : subject.data_dir;
    j["angle"] =
        "column k is subject angle theta = k*360/columns deg, theta = atan2(x, z) in the subject frame "
        "(0 = the face's +Z, growing counter-clockwise seen from above); the slit sees theta = -turntable "
        "angle";
    j["rows_note"] = "row r is at height y_top_mm - r*y_step_mm (subject frame, +Y up)";
    const std::string path = dir + "/cylinder.json";
    std::ofstream out(path);
    out << j.dump(2) << "\n";
    if (!out) return drivers::Status(drivers::StatusCode::kIo, "cannot write " + path);
    return drivers::Status::ok();
}

}  // namespace emask::sim::app
