// Writes the subject's true cylindrical texture and range R(θ, Y) into the
// truth folder once at start-up (docs/simulation.md "Ground truth").
#pragma once

#include <cstdint>
#include <string>

#include "emask/drivers/status.hpp"
#include "emask/sim/render.hpp"

namespace emask::sim::app {

inline constexpr std::uint32_t kCylinderColumns = 2048;  // the firmware's default panorama width
inline constexpr std::uint32_t kCylinderRows = 1024;
inline constexpr double kRangeQuantumMm = 0.01;  // cylinder_range.png: u16 × 0.01 mm, 0 = no surface

// Writes DIR/cylinder_rgb.png (RGB8), DIR/cylinder_range.png (16-bit gray,
// 0.01 mm per unit, 0 where the ray from the axis hits nothing) and
// DIR/cylinder.json (sizes, height of row 0, row step, quantum, angle
// convention). Errors: the subject's (naming the file), or the file that
// could not be written.
drivers::Status write_cylinder_truth(const std::string& dir, const SubjectOptions& subject,
                                     std::uint32_t columns = kCylinderColumns,
                                     std::uint32_t rows = kCylinderRows);

}  // namespace emask::sim::app
