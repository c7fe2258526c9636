#include "scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

namespace emask::sim::render {

namespace {

inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 normalized(const Vec3& a) {
    const float n = std::sqrt(dot(a, a));
    return n > 0.0F ? Vec3{a.x / n, a.y / n, a.z / n} : Vec3{0, 0, 0};
}

// Tiny inverse depth marking a background pixel that a dot's tail lit.
constexpr float kLitBackground = 1e-30F;

}  // namespace

SceneRenderer::SceneRenderer(const CameraModel& camera, Subject subject, const SceneParams& scene,
                             const SensorParams& sensor)
    : Renderer(camera), subject_(std::move(subject)), scene_(scene), sensor_(sensor) {
    const std::size_t nv = subject_.neutral_mm.size();
    for (auto* v : {&sx_, &sy_, &inv_z_, &shade_e_, &line_e_, &line_d_mm_, &tex_col_, &tex_row_}) {
        v->resize(nv);
    }
    subject_mm_.resize(nv);
    world_mm_.resize(nv);
    normal_.resize(nv);
    weights_.assign(subject_.shapes.size(), 0.0F);
    for (const auto& channel : subject_.performance.channels) {
        int index = -1;
        for (std::size_t s = 0; s < subject_.shapes.size(); ++s) {
            if (subject_.shapes[s].channel == channel) {
                index = static_cast<int>(s);
            }
        }
        channel_to_shape_.push_back(index);
    }
    // The texture sticks to the skin: coordinates come from the neutral pose.
    const auto tex_w = static_cast<float>(subject_.texture_width);
    for (std::size_t v = 0; v < nv; ++v) {
        const Vec3& p = subject_.neutral_mm[v];
        float col = subject_.col_at_angle0 + std::atan2(p.x, p.z) * subject_.cols_per_rad;
        col = std::fmod(col, tex_w);
        if (col < 0) {
            col += tex_w;
        }
        tex_col_[v] = col;
        tex_row_[v] = subject_.row_at_y0 - p.y * subject_.rows_per_mm;
    }
    const std::size_t texels = std::size_t{subject_.texture_width} * subject_.texture_height;
    albedo_rgb_.resize(texels * 3);
    albedo_y_.resize(texels);
    for (std::size_t t = 0; t < texels; ++t) {
        // Texture bytes are albedo × 255 (linear): the truth texture and the
        // frames then agree up to shading.
        for (int c = 0; c < 3; ++c) {
            albedo_rgb_[t * 3 + c] = static_cast<float>(subject_.texture_rgb[t * 3 + c]) / 255.0F;
        }
        albedo_y_[t] = 0.2126F * albedo_rgb_[t * 3] + 0.7152F * albedo_rgb_[t * 3 + 1] +
                       0.0722F * albedo_rgb_[t * 3 + 2];
    }
    const std::size_t pixels = std::size_t{camera.width_px} * camera.height_px;
    inv_depth_.resize(pixels);
    electrons_.resize(pixels * 3);
}

void SceneRenderer::pose(const RenderInput& input) {
    std::fill(weights_.begin(), weights_.end(), 0.0F);
    const Performance& perf = subject_.performance;
    const std::size_t samples = perf.sample_count();
    if (input.scene == SceneKind::kTracking && samples >= 2) {
        // Loop the recording; linear interpolation between its samples.
        const double period_s = perf.times_s.back() - perf.times_s.front() + 1.0 / perf.sample_rate_hz;
        double t = std::fmod(input.performance_time_s, period_s);
        if (t < 0) {
            t += period_s;
        }
        t += perf.times_s.front();
        const auto it = std::upper_bound(perf.times_s.begin(), perf.times_s.end(), t);
        const std::size_t k0 =
            it == perf.times_s.begin() ? 0 : static_cast<std::size_t>(it - perf.times_s.begin()) - 1;
        const std::size_t k1 = (k0 + 1) % samples;
        const double t1 = k1 == 0 ? perf.times_s.front() + period_s : perf.times_s[k1];
        const auto frac =
            static_cast<float>(std::clamp((t - perf.times_s[k0]) / (t1 - perf.times_s[k0]), 0.0, 1.0));
        const std::size_t nc = perf.channels.size();
        for (std::size_t c = 0; c < nc; ++c) {
            if (channel_to_shape_[c] >= 0) {
                const float w = perf.weights[k0 * nc + c] * (1.0F - frac) + perf.weights[k1 * nc + c] * frac;
                weights_[static_cast<std::size_t>(channel_to_shape_[c])] = w;
            }
        }
    }
    std::copy(subject_.neutral_mm.begin(), subject_.neutral_mm.end(), subject_mm_.begin());
    for (std::size_t s = 0; s < subject_.shapes.size(); ++s) {
        const float w = weights_[s];
        if (w == 0.0F) {
            continue;
        }
        const Shape& shape = subject_.shapes[s];
        for (std::size_t e = 0; e < shape.vertex.size(); ++e) {
            Vec3& p = subject_mm_[shape.vertex[e]];
            p.x += w * shape.delta_mm[e].x;
            p.y += w * shape.delta_mm[e].y;
            p.z += w * shape.delta_mm[e].z;
        }
    }
    // Area-weighted vertex normals, in the subject frame.
    std::fill(normal_.begin(), normal_.end(), Vec3{});
    for (const auto& t : subject_.triangles) {
        const Vec3 n =
            cross(sub(subject_mm_[t[1]], subject_mm_[t[0]]), sub(subject_mm_[t[2]], subject_mm_[t[0]]));
        for (const auto v : t) {
            normal_[v].x += n.x;
            normal_[v].y += n.y;
            normal_[v].z += n.z;
        }
    }
    // Subject → world: R_y(angle); world → camera: depth = distance − z.
    const auto c = static_cast<float>(std::cos(input.turntable_angle_rad));
    const auto s = static_cast<float>(std::sin(input.turntable_angle_rad));
    const CameraModel& cam = camera();
    const auto f = static_cast<float>(cam.focal_px);
    const auto cx = static_cast<float>(cam.cx_px);
    const auto cy = static_cast<float>(cam.cy_px);
    const auto dist = static_cast<float>(cam.distance_mm);
    for (std::size_t v = 0; v < subject_mm_.size(); ++v) {
        const Vec3& p = subject_mm_[v];
        const Vec3 w{c * p.x + s * p.z, p.y, -s * p.x + c * p.z};
        world_mm_[v] = w;
        const Vec3 n = normalized(normal_[v]);
        normal_[v] = {c * n.x + s * n.z, n.y, -s * n.x + c * n.z};
        const float depth = dist - w.z;
        const float iz = depth > 1.0F ? 1.0F / depth : 0.0F;  // 0: behind the camera, never drawn
        inv_z_[v] = iz;
        sx_[v] = cx + f * w.x * iz;
        sy_[v] = cy - f * w.y * iz;
    }
}

void SceneRenderer::shade_vertices(const RenderInput& input, bool /*rgb*/) {
    const auto exposure_us = static_cast<float>(input.exposure_us);
    const float photo = static_cast<float>(input.photo_light) * exposure_us * scene_.photo_e_per_us;
    const float coax = static_cast<float>(input.coax_light) * exposure_us * scene_.coax_skin_e_per_us;
    const float line = static_cast<float>(input.line_light) * exposure_us * scene_.line_e_per_us;
    const Vec3 camera_mm{0, 0, static_cast<float>(camera().distance_mm)};
    const auto pa = static_cast<float>(scene_.line_projector_angle_rad);
    const Vec3 projector_mm{camera_mm.z * std::sin(pa), 0, camera_mm.z * std::cos(pa)};
    const Vec3 plane_normal{std::cos(pa), 0, -std::sin(pa)};  // the plane holds the axis and the projector
    for (std::size_t v = 0; v < world_mm_.size(); ++v) {
        const Vec3& w = world_mm_[v];
        const Vec3& n = normal_[v];
        float e = 0;
        if (photo > 0) {
            const float lambert = std::max(0.0F, dot(n, normalized(sub(scene_.photo_light_mm, w))));
            e += photo * (lambert + scene_.ambient_fraction);
        }
        if (coax > 0) {
            e += coax * std::max(0.0F, dot(n, normalized(sub(camera_mm, w))));
        }
        shade_e_[v] = e;
        line_e_[v] = line > 0 ? line * std::max(0.0F, dot(n, normalized(sub(projector_mm, w)))) : 0.0F;
        line_d_mm_[v] = dot(plane_normal, w);
    }
}

void SceneRenderer::rasterize(bool rgb) {
    const CameraModel& cam = camera();
    const auto width = static_cast<int>(cam.width_px);
    const auto height = static_cast<int>(cam.height_px);
    const int tex_w = static_cast<int>(subject_.texture_width);
    const int tex_h = static_cast<int>(subject_.texture_height);
    const auto tex_wf = static_cast<float>(tex_w);
    const float max_row = static_cast<float>(tex_h - 1);
    const bool any_line = std::any_of(line_e_.begin(), line_e_.end(), [](float e) { return e > 0; });
    // The line's Gaussian sigma in mm at depth z is sigma_px · z / f.
    const float line_sigma_per_depth = scene_.line_sigma_px / static_cast<float>(cam.focal_px);
    float* const zbuf = inv_depth_.data();
    float* const out = electrons_.data();
    const float* const alb_rgb = albedo_rgb_.data();
    const float* const alb_y = albedo_y_.data();

    for (const auto& t : subject_.triangles) {
        std::uint32_t i0 = t[0];
        std::uint32_t i1 = t[1];
        std::uint32_t i2 = t[2];
        if (inv_z_[i0] == 0.0F || inv_z_[i1] == 0.0F || inv_z_[i2] == 0.0F) {
            continue;
        }
        float area = (sx_[i1] - sx_[i0]) * (sy_[i2] - sy_[i0]) - (sy_[i1] - sy_[i0]) * (sx_[i2] - sx_[i0]);
        // Counter-clockwise in the world is clockwise on the y-down image:
        // front faces have negative area here. Cull the rest.
        if (!(area < 0.0F)) {
            continue;
        }
        std::swap(i1, i2);
        area = -area;
        const float x0 = sx_[i0], y0 = sy_[i0], x1 = sx_[i1], y1 = sy_[i1], x2 = sx_[i2], y2 = sy_[i2];
        const int xmin = std::max(0, static_cast<int>(std::ceil(std::min({x0, x1, x2}))));
        const int xmax = std::min(width - 1, static_cast<int>(std::floor(std::max({x0, x1, x2}))));
        const int ymin = std::max(0, static_cast<int>(std::ceil(std::min({y0, y1, y2}))));
        const int ymax = std::min(height - 1, static_cast<int>(std::floor(std::max({y0, y1, y2}))));
        if (xmin > xmax || ymin > ymax) {
            continue;
        }
        const float inv_area = 1.0F / area;
        const float z0 = inv_z_[i0], z1 = inv_z_[i1], z2 = inv_z_[i2];
        // Attributes × 1/z for perspective-correct interpolation.
        float c0 = tex_col_[i0], c1 = tex_col_[i1], c2 = tex_col_[i2];
        const float cmin = std::min({c0, c1, c2});
        if (std::max({c0, c1, c2}) - cmin > 0.5F * tex_wf) {  // across the seam at the back
            c0 += c0 < 0.5F * tex_wf ? tex_wf : 0.0F;
            c1 += c1 < 0.5F * tex_wf ? tex_wf : 0.0F;
            c2 += c2 < 0.5F * tex_wf ? tex_wf : 0.0F;
        }
        const float a_col[3] = {c0 * z0, c1 * z1, c2 * z2};
        const float a_row[3] = {tex_row_[i0] * z0, tex_row_[i1] * z1, tex_row_[i2] * z2};
        const float a_shade[3] = {shade_e_[i0] * z0, shade_e_[i1] * z1, shade_e_[i2] * z2};
        const bool line_here = any_line && (line_e_[i0] > 0 || line_e_[i1] > 0 || line_e_[i2] > 0);
        const float a_line[3] = {line_e_[i0] * z0, line_e_[i1] * z1, line_e_[i2] * z2};
        const float a_d[3] = {line_d_mm_[i0] * z0, line_d_mm_[i1] * z1, line_d_mm_[i2] * z2};
        // Edge functions at the first pixel centre and their steps.
        const auto px = static_cast<float>(xmin);
        const auto py = static_cast<float>(ymin);
        const float e0dx = -(y2 - y1), e0dy = x2 - x1;
        const float e1dx = -(y0 - y2), e1dy = x0 - x2;
        const float e2dx = -(y1 - y0), e2dy = x1 - x0;
        float w0row = (x2 - x1) * (py - y1) - (y2 - y1) * (px - x1);
        float w1row = (x0 - x2) * (py - y2) - (y0 - y2) * (px - x2);
        float w2row = (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0);
        for (int y = ymin; y <= ymax; ++y, w0row += e0dy, w1row += e1dy, w2row += e2dy) {
            float w0 = w0row, w1 = w1row, w2 = w2row;
            const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(width);
            for (int x = xmin; x <= xmax; ++x, w0 += e0dx, w1 += e1dx, w2 += e2dx) {
                if (w0 < 0.0F || w1 < 0.0F || w2 < 0.0F) {
                    continue;
                }
                const float b0 = w0 * inv_area, b1 = w1 * inv_area, b2 = w2 * inv_area;
                const float iz = b0 * z0 + b1 * z1 + b2 * z2;
                const std::size_t idx = row + static_cast<std::size_t>(x);
                if (iz <= zbuf[idx]) {
                    continue;
                }
                zbuf[idx] = iz;
                const float depth = 1.0F / iz;
                const float col = (b0 * a_col[0] + b1 * a_col[1] + b2 * a_col[2]) * depth;
                const float trow = std::min(
                    max_row, std::max(0.0F, (b0 * a_row[0] + b1 * a_row[1] + b2 * a_row[2]) * depth));
                const float shade = (b0 * a_shade[0] + b1 * a_shade[1] + b2 * a_shade[2]) * depth;
                float line = 0;
                if (line_here) {
                    const float d = (b0 * a_d[0] + b1 * a_d[1] + b2 * a_d[2]) * depth;
                    const float sigma = line_sigma_per_depth * depth;
                    if (std::fabs(d) < 4.0F * sigma) {
                        line = (b0 * a_line[0] + b1 * a_line[1] + b2 * a_line[2]) * depth *
                               std::exp(-0.5F * d * d / (sigma * sigma));
                    }
                }
                // Bilinear texture: columns wrap, rows clamp.
                const auto ci = static_cast<int>(col);
                const float fc = col - static_cast<float>(ci);
                // Columns wrap; a seam-crossing triangle runs at most one turn past the
                // end, so a subtraction replaces the (slow) integer modulo.
                int ca = ci >= tex_w ? ci - tex_w : ci;
                if (ca >= tex_w) ca %= tex_w;
                const int cb = ca + 1 == tex_w ? 0 : ca + 1;
                const auto ri = std::min(tex_h - 2 < 0 ? 0 : tex_h - 2, static_cast<int>(trow));
                const float fr = std::min(1.0F, trow - static_cast<float>(ri));
                const int rb = std::min(tex_h - 1, ri + 1);
                const std::size_t t00 = static_cast<std::size_t>(ri * tex_w + ca);
                const std::size_t t01 = static_cast<std::size_t>(ri * tex_w + cb);
                const std::size_t t10 = static_cast<std::size_t>(rb * tex_w + ca);
                const std::size_t t11 = static_cast<std::size_t>(rb * tex_w + cb);
                const float w00 = (1 - fc) * (1 - fr), w01 = fc * (1 - fr), w10 = (1 - fc) * fr,
                            w11 = fc * fr;
                if (rgb) {
                    float* o = out + idx * 3;
                    for (int ch = 0; ch < 3; ++ch) {
                        const float albedo = w00 * alb_rgb[t00 * 3 + ch] + w01 * alb_rgb[t01 * 3 + ch] +
                                             w10 * alb_rgb[t10 * 3 + ch] + w11 * alb_rgb[t11 * 3 + ch];
                        // The line projector is a red laser: a little of it shows in green and blue.
                        o[ch] = albedo * (shade + line * (ch == 0 ? 1.0F : 0.1F));
                    }
                } else {
                    const float albedo =
                        w00 * alb_y[t00] + w01 * alb_y[t01] + w10 * alb_y[t10] + w11 * alb_y[t11];
                    out[idx] = albedo * (shade + line);
                }
            }
        }
    }
}

void SceneRenderer::draw_dots(const RenderInput& input, FrameTruth* truth, bool rgb) {
    const CameraModel& cam = camera();
    const auto f = static_cast<float>(cam.focal_px);
    const auto cx = static_cast<float>(cam.cx_px);
    const auto cy = static_cast<float>(cam.cy_px);
    const auto dist = static_cast<float>(cam.distance_mm);
    const auto width = static_cast<int>(cam.width_px);
    const auto height = static_cast<int>(cam.height_px);
    const Vec3 camera_mm{0, 0, dist};
    float blink_left = 0;
    float blink_right = 0;
    for (std::size_t s = 0; s < subject_.shapes.size(); ++s) {
        if (subject_.shapes[s].channel == "EyeBlinkLeft") {
            blink_left = weights_[s];
        } else if (subject_.shapes[s].channel == "EyeBlinkRight") {
            blink_right = weights_[s];
        }
    }
    const float energy =
        static_cast<float>(input.coax_light) * static_cast<float>(input.exposure_us) * scene_.dot_e_per_us;
    const float sigma_dot_mm = 0.5F * subject_.dot_radius_mm;  // a uniform disc's RMS radius per axis
    const float blur_var = scene_.psf_sigma_px * scene_.psf_sigma_px + 1.0F / 12.0F;  // optics + pixel box
    const std::size_t channels = rgb ? 3 : 1;
    if (truth != nullptr) {
        truth->dots.resize(subject_.dots.size());
    }
    for (std::size_t i = 0; i < subject_.dots.size(); ++i) {
        const Dot& d = subject_.dots[i];
        const Vec3& p = world_mm_[d.vertex];
        const Vec3& n = normal_[d.vertex];
        DotTruth dt;
        dt.id = static_cast<std::uint32_t>(i);
        const float depth = dist - p.z;
        if (depth <= 1.0F) {
            if (truth != nullptr) {
                truth->dots[i] = dt;
            }
            continue;
        }
        dt.x_px = static_cast<double>(cx) + static_cast<double>(f) * p.x / depth;
        dt.y_px = static_cast<double>(cy) - static_cast<double>(f) * p.y / depth;
        const Vec3 view = normalized(sub(camera_mm, p));
        const float cos_view = dot(n, view);
        const bool lid_closed = ((d.flags & kDotLidLeft) != 0 && blink_left > kBlinkHideWeight) ||
                                ((d.flags & kDotLidRight) != 0 && blink_right > kBlinkHideWeight);
        const auto xr = static_cast<int>(std::lround(dt.x_px));
        const auto yr = static_cast<int>(std::lround(dt.y_px));
        bool visible =
            cos_view > scene_.dot_min_cos && !lid_closed && xr >= 0 && yr >= 0 && xr < width && yr < height;
        if (visible) {
            // Occluded when the surface drawn at the centre pixel is clearly
            // in front; the allowance grows with the slope seen at that pixel.
            const float iz = inv_depth_[static_cast<std::size_t>(yr) * static_cast<std::size_t>(width) +
                                        static_cast<std::size_t>(xr)];
            const float tan_view = std::sqrt(std::max(0.0F, 1.0F - cos_view * cos_view)) / cos_view;
            const float tolerance =
                scene_.occlusion_tolerance_mm + std::min(10.0F, 0.75F * depth / f * tan_view);
            visible = iz > 0.0F && 1.0F / iz > depth - tolerance;
        }
        dt.visible = visible;
        if (visible && energy > 0.0F) {
            // The dot's Gaussian in its tangent plane, mapped to the image by
            // the local Jacobian of the projection, plus the blur.
            const Vec3 helper = std::fabs(n.y) < 0.9F ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
            const Vec3 t1 = normalized(cross(n, helper));
            const Vec3 t2 = cross(n, t1);
            auto jac = [&](const Vec3& t, float& du, float& dv) {
                constexpr float kStepMm = 0.01F;
                const Vec3 q{p.x + t.x * kStepMm, p.y + t.y * kStepMm, p.z + t.z * kStepMm};
                const float dq = dist - q.z;
                du = (f * q.x / dq - f * p.x / depth) / kStepMm;
                dv = (-f * q.y / dq + f * p.y / depth) / kStepMm;
            };
            float au = 0, av = 0, bu = 0, bv = 0;
            jac(t1, au, av);
            jac(t2, bu, bv);
            const float s2 = sigma_dot_mm * sigma_dot_mm;
            const float gxx = s2 * (au * au + bu * bu), gxy = s2 * (au * av + bu * bv),
                        gyy = s2 * (av * av + bv * bv);
            const float sxx = gxx + blur_var, sxy = gxy, syy = gyy + blur_var;
            const float det_geom = std::max(1e-12F, gxx * gyy - gxy * gxy);
            const float det = sxx * syy - sxy * sxy;
            const float brightness = energy * std::pow(cos_view, scene_.dot_falloff_exponent);
            // Blurring spreads the same energy: the peak drops by sqrt(det ratio).
            const float peak_e = brightness * std::sqrt(det_geom / det);
            dt.peak = sensor_.expected_dn(peak_e, input.analogue_gain);
            const float ixx = syy / det, ixy = -sxy / det, iyy = sxx / det;
            const float reach = 3.5F * std::sqrt(0.5F * (sxx + syy) +
                                                 std::sqrt(0.25F * (sxx - syy) * (sxx - syy) + sxy * sxy));
            const auto fx = static_cast<float>(dt.x_px);
            const auto fy = static_cast<float>(dt.y_px);
            const int x_lo = std::max(0, static_cast<int>(std::ceil(fx - reach)));
            const int x_hi = std::min(width - 1, static_cast<int>(std::floor(fx + reach)));
            const int y_lo = std::max(0, static_cast<int>(std::ceil(fy - reach)));
            const int y_hi = std::min(height - 1, static_cast<int>(std::floor(fy + reach)));
            for (int y = y_lo; y <= y_hi; ++y) {
                const float dy = static_cast<float>(y) - fy;
                for (int x = x_lo; x <= x_hi; ++x) {
                    const float dx = static_cast<float>(x) - fx;
                    const float e =
                        peak_e * std::exp(-0.5F * (ixx * dx * dx + 2.0F * ixy * dx * dy + iyy * dy * dy));
                    const std::size_t idx = static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                                            static_cast<std::size_t>(x);
                    if (inv_depth_[idx] == 0.0F) {
                        inv_depth_[idx] = kLitBackground;
                        for (std::size_t c = 0; c < channels; ++c) {
                            electrons_[idx * channels + c] = 0.0F;
                        }
                    }
                    for (std::size_t c = 0; c < channels; ++c) {
                        electrons_[idx * channels + c] += e;  // retroreflected coax light is white
                    }
                }
            }
        }
        if (truth != nullptr) {
            truth->dots[i] = dt;
        }
    }
}

void SceneRenderer::render(const RenderInput& input, std::uint8_t* pixels, std::size_t stride_bytes,
                           FrameTruth* truth) {
    const CameraModel& cam = camera();
    const bool rgb = input.format == RenderFormat::kRgb888;
    const std::size_t channels = rgb ? 3 : 1;
    const std::size_t row_bytes = std::size_t{cam.width_px} * channels;
    pose(input);
    shade_vertices(input, rgb);
    std::fill(inv_depth_.begin(), inv_depth_.end(), 0.0F);
    rasterize(rgb);
    if (input.scene == SceneKind::kTracking) {
        draw_dots(input, truth, rgb);
    } else if (truth != nullptr) {
        truth->dots.clear();  // the scan subject carries no dots
    }
    if (pixels == nullptr || stride_bytes < row_bytes) {
        return;  // documented precondition; nothing is written
    }
    rng_.reseed(input.noise_seed);
    for (std::uint32_t y = 0; y < cam.height_px; ++y) {
        sensor_.expose_row(electrons_.data() + std::size_t{y} * row_bytes,
                           inv_depth_.data() + std::size_t{y} * cam.width_px, row_bytes, channels,
                           input.analogue_gain, rng_, pixels + std::size_t{y} * stride_bytes);
    }
}

}  // namespace emask::sim::render
