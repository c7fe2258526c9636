// The virtual subject: a head mesh with expression shapes, retroreflective
// dots, a cylindrical skin texture and a recorded performance. Loaded from
// tests/sim/data (docs/sim/render.md, "Subject file") or built procedurally.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "emask/drivers/status.hpp"

namespace emask::sim::render {

struct Vec3 {
    float x = 0;
    float y = 0;
    float z = 0;
};

// One expression shape: sparse per-vertex offsets, millimetres.
struct Shape {
    std::string channel;  // ARKit channel as named in the performance CSV, e.g. "EyeBlinkLeft"
    std::vector<std::uint32_t> vertex;
    std::vector<Vec3> delta_mm;
};

inline constexpr std::uint8_t kDotLidLeft = 1;   // hidden while EyeBlinkLeft > kBlinkHideWeight
inline constexpr std::uint8_t kDotLidRight = 2;  // hidden while EyeBlinkRight > kBlinkHideWeight
inline constexpr float kBlinkHideWeight = 0.5F;

struct Dot {
    std::uint32_t vertex = 0;
    std::uint8_t flags = 0;
};

// Expression weights over time (about 60 Hz, as recorded); looped on
// playback with a period of the last time plus one nominal sample.
struct Performance {
    std::string name;
    double sample_rate_hz = 60.0;       // nominal: closes the loop after the last sample
    std::vector<double> times_s;        // strictly increasing, from 0
    std::vector<std::string> channels;  // column names (shape channels)
    std::vector<float> weights;         // samples × channels
    std::size_t sample_count() const { return channels.empty() ? 0 : weights.size() / channels.size(); }
};

struct Subject {
    std::vector<Vec3> neutral_mm;                         // subject frame
    std::vector<std::array<std::uint16_t, 3>> triangles;  // counter-clockwise seen from outside
    std::vector<Shape> shapes;
    std::vector<Dot> dots;
    float dot_radius_mm = 1.5F;
    // Texture: RGB, rows = height (top first), columns = angle; sRGB bytes.
    std::uint32_t texture_width = 0;
    std::uint32_t texture_height = 0;
    std::vector<std::uint8_t> texture_rgb;
    // Cylindrical mapping of subject point p: column = col_at_angle0 +
    // atan2(p.x, p.z) · cols_per_rad (wraps), row = row_at_y0 − p.y · rows_per_mm.
    float col_at_angle0 = 0;
    float cols_per_rad = 0;
    float row_at_y0 = 0;
    float rows_per_mm = 0;
    Performance performance;
};

inline constexpr const char* kSubjectFile = "ict_head.emsb";
inline constexpr const char* kDefaultPerformance = "dao";

// Loads DIR/ict_head.emsb and DIR/PERFORMANCE.csv (performance empty: "dao").
// Errors: kNotFound naming the missing file, kProtocol naming the file and the
// offset/line/field that is wrong (bad magic, version, sizes, CRC, indices).
drivers::Expected<Subject> load_subject(const std::string& data_dir, const std::string& performance);

// Parses a subject file already in memory; `name` is used in error messages.
drivers::Expected<Subject> parse_subject(const std::vector<std::uint8_t>& bytes, const std::string& name);

// Parses a performance CSV: header "time_s,CHANNEL,...", then one row per
// sample at 60 Hz. Every channel must name a shape of `subject`.
drivers::Status parse_performance(const std::string& text, const std::string& name, Subject& subject);

// The built-in fallback: an ellipsoid head with a nose bump, a procedural skin,
// 30 dots (two on each upper eyelid), blink and jaw shapes and a synthetic
// 4 s performance with one blink.
Subject make_procedural_subject();

// The subject named by options-style arguments: data_dir empty → procedural.
drivers::Expected<Subject> subject_for(const std::string& data_dir, const std::string& performance);

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept;

}  // namespace emask::sim::render
