// make_renderer() and cylindrical_truth(): the public face of the renderer.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "emask/sim/render.hpp"
#include "scene.hpp"
#include "subject.hpp"

namespace emask::sim {

using drivers::Expected;
using drivers::Status;
using drivers::StatusCode;

const char* to_string(SceneKind scene) noexcept {
    switch (scene) {
        case SceneKind::kScan: return "scan";
        case SceneKind::kTracking: return "tracking";
    }
    return "unknown";
}

namespace {

Status check_camera(const CameraModel& camera) {
    if (camera.width_px == 0 || camera.height_px == 0 || camera.width_px > 16384 ||
        camera.height_px > 16384) {
        return {StatusCode::kInvalidArgument, "renderer: camera size " + std::to_string(camera.width_px) +
                                                  "x" + std::to_string(camera.height_px) +
                                                  " out of range 1..16384"};
    }
    if (!(camera.focal_px > 0) || !(camera.distance_mm > 0) || !std::isfinite(camera.cx_px) ||
        !std::isfinite(camera.cy_px)) {
        return {StatusCode::kInvalidArgument, "renderer: camera focal_px and distance_mm must be positive"};
    }
    return Status::ok();
}

}  // namespace

Expected<std::unique_ptr<Renderer>> make_renderer(const CameraModel& camera, const SubjectOptions& subject) {
    if (auto st = check_camera(camera); !st) {
        return st;
    }
    auto loaded = render::subject_for(subject.data_dir, subject.performance);
    if (!loaded) {
        return loaded.status();
    }
    std::unique_ptr<Renderer> renderer = std::make_unique<render::SceneRenderer>(
        camera, std::move(*loaded), render::SceneParams{}, render::SensorParams{});
    return renderer;
}

Expected<CylindricalTruth> cylindrical_truth(const SubjectOptions& options, std::uint32_t columns,
                                             std::uint32_t rows) {
    if (columns == 0 || rows == 0 || columns > 8192 || rows > 8192) {
        return Status{StatusCode::kInvalidArgument, "cylindrical_truth: size " + std::to_string(columns) +
                                                        "x" + std::to_string(rows) + " out of range 1..8192"};
    }
    auto loaded = render::subject_for(options.data_dir, options.performance);
    if (!loaded) {
        return loaded.status();
    }
    const render::Subject& s = *loaded;
    float y_min = std::numeric_limits<float>::max();
    float y_max = std::numeric_limits<float>::lowest();
    for (const auto& p : s.neutral_mm) {
        y_min = std::min(y_min, p.y);
        y_max = std::max(y_max, p.y);
    }
    CylindricalTruth out;
    out.columns = columns;
    out.rows = rows;
    out.y_step_mm = static_cast<double>(y_max - y_min) / rows;
    out.y_top_mm = static_cast<double>(y_max) - 0.5 * out.y_step_mm;
    out.radius_mm.assign(std::size_t{rows} * columns, 0.0F);
    out.rgb.assign(std::size_t{rows} * columns * 3, 0);
    const double two_pi = 2.0 * std::numbers::pi;
    // Each triangle cut by the plane Y = row height gives a segment in XZ;
    // every column ray from the axis that crosses it gets a hit; the outermost
    // hit is the range (what a scanner outside the head sees).
    for (const auto& t : s.triangles) {
        const render::Vec3* v[3] = {&s.neutral_mm[t[0]], &s.neutral_mm[t[1]], &s.neutral_mm[t[2]]};
        const float ty_min = std::min({v[0]->y, v[1]->y, v[2]->y});
        const float ty_max = std::max({v[0]->y, v[1]->y, v[2]->y});
        const double r_first = std::ceil((out.y_top_mm - ty_max) / out.y_step_mm);
        const double r_last = std::floor((out.y_top_mm - ty_min) / out.y_step_mm);
        for (double rd = std::max(0.0, r_first); rd <= std::min<double>(rows - 1, r_last); rd += 1.0) {
            const auto r = static_cast<std::uint32_t>(rd);
            const double y = out.y_top_mm - rd * out.y_step_mm;
            double px[2] = {};
            double pz[2] = {};
            int found = 0;
            for (int e = 0; e < 3 && found < 2; ++e) {
                const render::Vec3& a = *v[e];
                const render::Vec3& b = *v[(e + 1) % 3];
                if ((a.y - y) * (b.y - y) > 0 || a.y == b.y) {
                    continue;
                }
                const double k = (y - a.y) / (b.y - a.y);
                px[found] = a.x + k * (b.x - a.x);
                pz[found] = a.z + k * (b.z - a.z);
                ++found;
            }
            if (found < 2) {
                continue;
            }
            double th0 = std::atan2(px[0], pz[0]);
            double th1 = std::atan2(px[1], pz[1]);
            if (th1 < th0) {
                std::swap(th0, th1);
            }
            if (th1 - th0 > std::numbers::pi) {  // the short way round, across ±180°
                std::swap(th0, th1);
                th1 += two_pi;
            }
            const double ex = px[1] - px[0];
            const double ez = pz[1] - pz[0];
            const double cross_pe = px[0] * ez - pz[0] * ex;
            for (double kd = std::ceil(th0 / two_pi * columns); kd <= std::floor(th1 / two_pi * columns);
                 kd += 1.0) {
                const double th = kd * two_pi / columns;
                const double dx = std::sin(th);
                const double dz = std::cos(th);
                const double denom = dx * ez - dz * ex;
                if (std::fabs(denom) < 1e-12) {
                    continue;
                }
                const double range = cross_pe / denom;
                auto k = static_cast<std::int64_t>(kd) % static_cast<std::int64_t>(columns);
                if (k < 0) {
                    k += columns;
                }
                float& cell = out.radius_mm[std::size_t{r} * columns + static_cast<std::size_t>(k)];
                if (range > 0 && range > cell) {
                    cell = static_cast<float>(range);
                }
            }
        }
    }
    // Colour: the cylindrical texture where the ray hit (the mapping is
    // cylindrical, so it depends on angle and height only).
    for (std::uint32_t r = 0; r < rows; ++r) {
        const double y = out.y_top_mm - r * out.y_step_mm;
        const double trow = std::clamp(s.row_at_y0 - y * s.rows_per_mm, 0.0, s.texture_height - 1.0);
        for (std::uint32_t k = 0; k < columns; ++k) {
            const std::size_t cell = std::size_t{r} * columns + k;
            if (out.radius_mm[cell] <= 0) {
                continue;
            }
            double th = k * two_pi / columns;
            if (th > std::numbers::pi) {
                th -= two_pi;
            }
            double col =
                std::fmod(s.col_at_angle0 + th * s.cols_per_rad, static_cast<double>(s.texture_width));
            if (col < 0) {
                col += s.texture_width;
            }
            const auto c0 = static_cast<std::uint32_t>(col) % s.texture_width;
            const std::uint32_t c1 = (c0 + 1) % s.texture_width;
            const auto r0 = std::min(s.texture_height - 1, static_cast<std::uint32_t>(trow));
            const std::uint32_t r1 = std::min(s.texture_height - 1, r0 + 1);
            const double fc = col - std::floor(col);
            const double fr = trow - r0;
            for (int ch = 0; ch < 3; ++ch) {
                auto at = [&](std::uint32_t rr, std::uint32_t cc) {
                    return static_cast<double>(
                        s.texture_rgb[(std::size_t{rr} * s.texture_width + cc) * 3 + ch]);
                };
                const double value = (1 - fr) * ((1 - fc) * at(r0, c0) + fc * at(r0, c1)) +
                                     fr * ((1 - fc) * at(r1, c0) + fc * at(r1, c1));
                out.rgb[cell * 3 + ch] =
                    static_cast<std::uint8_t>(std::lround(std::clamp(value, 0.0, 255.0)));
            }
        }
    }
    return out;
}

}  // namespace emask::sim
