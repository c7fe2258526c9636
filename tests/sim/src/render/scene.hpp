// The scene renderer behind make_renderer(): CPU rasterizer, lights, dots and
// the sensor (docs/sim/render.md). Internal; tests use it for its constants.
#pragma once

#include <cstdint>
#include <vector>

#include "emask/sim/render.hpp"
#include "sensor.hpp"
#include "subject.hpp"

namespace emask::sim::render {

// Light and material constants (electrons per microsecond of exposure at
// channel energy 1, for a white surface facing the light).
struct SceneParams {
    Vec3 photo_light_mm{250.0F, 300.0F, 950.0F};  // near the camera, above and right
    float photo_e_per_us = 2.0F;
    float ambient_fraction = 0.08F;     // of the photo light, from the room, on every surface
    float coax_skin_e_per_us = 0.1F;    // skin under the coaxial light: stays dark
    float dot_e_per_us = 12.0F;         // a dot facing the camera under the coaxial light
    float dot_falloff_exponent = 2.0F;  // brightness × cos(angle to the view)^k
    float dot_min_cos = 0.1F;           // dots seen more obliquely than ~84° are not visible
    float psf_sigma_px = 0.5F;          // optics blur
    double line_projector_angle_rad = 0.5235987755982988;  // 30° from the camera, on +X
    float line_e_per_us = 6.0F;
    float line_sigma_px = 1.2F;  // Gaussian profile of the projected line
    float occlusion_tolerance_mm = 1.5F;
};

class SceneRenderer final : public Renderer {
public:
    SceneRenderer(const CameraModel& camera, Subject subject, const SceneParams& scene,
                  const SensorParams& sensor);
    void render(const RenderInput& input, std::uint8_t* pixels, std::size_t stride_bytes,
                FrameTruth* truth) override;

    const Subject& subject() const noexcept { return subject_; }
    const SceneParams& scene_params() const noexcept { return scene_; }
    const Sensor& sensor() const noexcept { return sensor_; }
    // Expression weight of each shape at the last tracking frame.
    const std::vector<float>& shape_weights() const noexcept { return weights_; }
    // The noiseless electrons of the last frame (pixels × channels) and the
    // depth buffer (1 / depth_mm, 0 where nothing was drawn).
    const std::vector<float>& electrons() const noexcept { return electrons_; }
    const std::vector<float>& inverse_depth() const noexcept { return inv_depth_; }

private:
    void pose(const RenderInput& input);
    void shade_vertices(const RenderInput& input, bool rgb);
    void rasterize(bool rgb);
    void draw_dots(const RenderInput& input, FrameTruth* truth, bool rgb);

    Subject subject_;
    SceneParams scene_;
    Sensor sensor_;
    Xoshiro256 rng_{0};
    std::vector<int> channel_to_shape_;  // performance column → shape index
    std::vector<float> weights_;         // per shape
    // Per vertex, recomputed every frame.
    std::vector<Vec3> subject_mm_;
    std::vector<Vec3> world_mm_;
    std::vector<Vec3> normal_;
    std::vector<float> sx_, sy_, inv_z_;
    std::vector<float> shade_e_, line_e_, line_d_mm_;
    std::vector<float> tex_col_, tex_row_;  // fixed: from the neutral pose
    // Linear albedo texture, RGB and luminance.
    std::vector<float> albedo_rgb_;
    std::vector<float> albedo_y_;
    // Frame buffers.
    std::vector<float> inv_depth_;
    std::vector<float> electrons_;  // w × h × 3 (mono uses the first w × h)
};

}  // namespace emask::sim::render
