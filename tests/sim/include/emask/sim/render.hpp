// The contract between the virtual camera (timing, transport, truth file)
// and the scene renderer (CPU rasterizer, subject, sensor noise).
//
// Coordinate frames (docs/simulation.md):
//   world    millimetres; origin on the turntable axis at the height of the
//            camera's optical centre; +Y up along the axis; the camera sits
//            on +Z looking towards -Z (at the axis); +X to the camera's right.
//   subject  the head's own frame, turned with the table: a subject point p
//            is at R_y(angle) p in the world, angle as in TurntableSample. At
//            angle 0 the face looks along +Z, into the camera.
//   image    pixels; x right, y down; (0,0) is the centre of the top-left
//            pixel. The axis projects to column cx_px (the slit).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "emask/drivers/clock.hpp"
#include "emask/drivers/status.hpp"

namespace emask::sim {

enum class SceneKind : std::uint8_t {
    kScan,      // the textured head on the turntable, photo light, line projector
    kTracking,  // retroreflective dots on a performing face, coaxial light
};
const char* to_string(SceneKind scene) noexcept;  // "scan", "tracking"

// A pinhole camera at (0, 0, distance_mm) looking along -Z.
struct CameraModel {
    std::uint32_t width_px = 640;
    std::uint32_t height_px = 480;
    double focal_px = 800.0;  // fx = fy
    double cx_px = 319.5;     // principal point; the axis projects here
    double cy_px = 239.5;
    double distance_mm = 1000.0;  // optical centre to the turntable axis
};

enum class RenderFormat : std::uint8_t { kMono8, kRgb888 };

// Everything one frame depends on, sampled by the camera at mid-exposure.
struct RenderInput {
    SceneKind scene = SceneKind::kTracking;
    RenderFormat format = RenderFormat::kMono8;
    drivers::MonotonicUs mid_exposure_us = 0;
    std::uint32_t exposure_us = 1000;
    float analogue_gain = 1.0F;      // multiplier
    double turntable_angle_rad = 0;  // at mid-exposure
    // Light energy over the exposure per channel, from World::light_exposure
    // (fraction of the exposure the channel emitted × its intensity, 0..1).
    double photo_light = 0;
    double coax_light = 0;
    double line_light = 0;
    double performance_time_s = 0;  // where in the recorded performance the face is
    std::uint64_t noise_seed = 0;   // per-frame sensor noise stream
};

// One retroreflective dot's truth for one frame.
struct DotTruth {
    std::uint32_t id = 0;  // stable over the session (index into the subject's dots)
    double x_px = 0;       // true projected centre
    double y_px = 0;
    bool visible = false;  // in view, facing the camera, not occluded, not behind a closed eyelid
    double peak = 0;       // expected peak brightness, digital numbers (0 when not lit)
};

struct FrameTruth {
    std::vector<DotTruth> dots;  // capacity reserved at construction; one per subject dot
};

class Renderer {
public:
    virtual ~Renderer() = default;
    const CameraModel& camera() const noexcept { return camera_; }
    // Renders one frame into `pixels` (rows of `stride_bytes`, width ×
    // height of camera(), 1 or 3 bytes per pixel by input.format) and fills
    // `truth` (may be null). No allocation in steady state.
    virtual void render(const RenderInput& input, std::uint8_t* pixels, std::size_t stride_bytes,
                        FrameTruth* truth) = 0;

protected:
    explicit Renderer(const CameraModel& camera) : camera_(camera) {}

private:
    CameraModel camera_;
};

struct SubjectOptions {
    // Folder with the subject files (tests/sim/data by default); empty: the
    // built-in procedural head.
    std::string data_dir;
    std::string performance;  // recording name in data_dir (e.g. "dao"); empty: the default
};

// Loads the subject and makes a renderer for `camera`. Errors: kNotFound /
// kProtocol naming the file that is missing or broken.
drivers::Expected<std::unique_ptr<Renderer>> make_renderer(const CameraModel& camera,
                                                           const SubjectOptions& subject);

// Ground truth of the subject itself, written once per run (docs/simulation.md):
// the cylindrical texture (RGB, columns = angle, rows = height) and the range
// R(θ, Y) ray-cast from the axis, in the subject frame.
struct CylindricalTruth {
    std::uint32_t columns = 0;  // angle samples over 360°, column k at k·360/columns degrees
    std::uint32_t rows = 0;     // height samples, row 0 at y_top_mm
    double y_top_mm = 0;
    double y_step_mm = 0;           // positive: rows go down
    std::vector<float> radius_mm;   // rows × columns, 0 where the ray hits nothing
    std::vector<std::uint8_t> rgb;  // rows × columns × 3
};

drivers::Expected<CylindricalTruth> cylindrical_truth(const SubjectOptions& subject, std::uint32_t columns,
                                                      std::uint32_t rows);

}  // namespace emask::sim
