// The scene renderer against geometry it must reproduce: the pinhole
// projection, dot centroids, lighting, occlusion, blinks, the turntable, the
// line projector, determinism and the cylindrical truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "emask/sim/render.hpp"
#include "scene.hpp"
#include "subject.hpp"

namespace emask::sim::render {
namespace {

CameraModel vga() {
    CameraModel c;
    c.width_px = 640;
    c.height_px = 480;
    c.focal_px = 1600.0;  // a tighter view: the head spans ~300 px
    c.cx_px = 319.5;
    c.cy_px = 239.5;
    c.distance_mm = 1000.0;
    return c;
}

SceneRenderer make(bool ict, SceneParams scene = {}) {
    Subject s = ict ? *load_subject(EMASK_SIM_DATA_DIR, "") : make_procedural_subject();
    return SceneRenderer(vga(), std::move(s), scene, SensorParams{});
}

RenderInput tracking(double angle_rad = 0, double t_s = 0.5) {
    RenderInput in;
    in.scene = SceneKind::kTracking;
    in.exposure_us = 1000;
    in.coax_light = 1.0;
    in.turntable_angle_rad = angle_rad;
    in.performance_time_s = t_s;
    return in;
}

struct Frame {
    std::vector<std::uint8_t> pixels;
    FrameTruth truth;
};

Frame run(SceneRenderer& r, const RenderInput& in) {
    Frame f;
    const std::size_t ch = in.format == RenderFormat::kRgb888 ? 3 : 1;
    f.pixels.resize(std::size_t{r.camera().width_px} * r.camera().height_px * ch);
    f.truth.dots.reserve(r.subject().dots.size());
    r.render(in, f.pixels.data(), r.camera().width_px * ch, &f.truth);
    return f;
}

TEST(Render, DotTruthIsThePinholeProjection) {
    auto r = make(false);
    for (const double angle : {0.0, 0.4}) {
        const Frame f = run(r, tracking(angle, 0.5));
        ASSERT_EQ(f.truth.dots.size(), r.subject().dots.size());
        const CameraModel& cam = r.camera();
        int checked = 0;
        for (std::size_t i = 0; i < f.truth.dots.size(); ++i) {
            const Dot& d = r.subject().dots[i];
            const Vec3 p = r.subject().neutral_mm[d.vertex];
            if (d.flags != 0 || p.y < -35.0F) {
                continue;  // moved by the blink or jaw shapes
            }
            const double x = std::cos(angle) * p.x + std::sin(angle) * p.z;
            const double z = -std::sin(angle) * p.x + std::cos(angle) * p.z;
            const double depth = cam.distance_mm - z;
            const double u = cam.cx_px + cam.focal_px * x / depth;
            const double v = cam.cy_px - cam.focal_px * p.y / depth;
            EXPECT_GT(f.truth.dots[i].x_px, u - 1e-3);
            EXPECT_LT(f.truth.dots[i].x_px, u + 1e-3);
            EXPECT_GT(f.truth.dots[i].y_px, v - 1e-3);
            EXPECT_LT(f.truth.dots[i].y_px, v + 1e-3);
            EXPECT_EQ(f.truth.dots[i].id, i);
            ++checked;
        }
        EXPECT_GE(checked, 20);
    }
}

TEST(Render, DotCentroidMatchesTruth) {
    SceneParams scene;
    scene.coax_skin_e_per_us = 0;  // dots alone in the noiseless electrons
    auto r = make(true, scene);
    const Frame f = run(r, tracking(0.2, 0.5));
    const auto w = static_cast<int>(r.camera().width_px);
    const auto& e = r.electrons();
    int checked = 0;
    for (const auto& d : f.truth.dots) {
        if (!d.visible || d.peak >= 250.0 || d.x_px < 6 || d.y_px < 6 || d.x_px > w - 7 ||
            d.y_px > static_cast<double>(r.camera().height_px) - 7) {
            continue;
        }
        double sum = 0, sx = 0, sy = 0;
        const auto x0 = static_cast<int>(std::lround(d.x_px));
        const auto y0 = static_cast<int>(std::lround(d.y_px));
        for (int y = y0 - 5; y <= y0 + 5; ++y) {
            for (int x = x0 - 5; x <= x0 + 5; ++x) {
                const float v = e[static_cast<std::size_t>(y * w + x)];
                sum += v;
                sx += v * x;
                sy += v * y;
            }
        }
        ASSERT_GT(sum, 0.0);
        // Neighbouring dots can overlap the window; only isolated ones are checked.
        bool isolated = true;
        for (const auto& o : f.truth.dots) {
            isolated =
                isolated && (&o == &d || !o.visible || std::hypot(o.x_px - d.x_px, o.y_px - d.y_px) > 12.0);
        }
        if (!isolated) {
            continue;
        }
        EXPECT_NEAR(sx / sum, d.x_px, 0.05) << "dot " << d.id;
        EXPECT_NEAR(sy / sum, d.y_px, 0.05) << "dot " << d.id;
        ++checked;
    }
    EXPECT_GE(checked, 15);
}

TEST(Render, DotsDarkWithoutCoaxLight) {
    auto r = make(true);
    RenderInput in = tracking(0, 0.5);
    const Frame lit = run(r, in);
    in.coax_light = 0;
    const Frame dark = run(r, in);
    int visible = 0;
    for (const auto& d : dark.truth.dots) {
        EXPECT_EQ(d.peak, 0.0);
        visible += d.visible ? 1 : 0;  // still geometrically visible, just not lit
    }
    EXPECT_GT(visible, 25);
    // Only read noise (4 e ≈ 0.1 DN) remains.
    EXPECT_LE(*std::max_element(dark.pixels.begin(), dark.pixels.end()), 1);
    EXPECT_GT(*std::max_element(lit.pixels.begin(), lit.pixels.end()), 100);
    // Lit: every visible dot has a peak; the frontal ones are bright.
    double brightest = 0;
    for (const auto& d : lit.truth.dots) {
        if (d.visible) {
            EXPECT_GT(d.peak, 1.0);
            EXPECT_LE(d.peak, 255.0);
            brightest = std::max(brightest, d.peak);
        }
    }
    EXPECT_GT(brightest, 150.0);
}

TEST(Render, DotBrightnessFallsOffWithAngle) {
    auto r = make(false);
    // The grid dot nearest the face centre at the height of the origin.
    std::size_t centre = 0;
    float best = 1e9F;
    for (std::size_t i = 0; i < r.subject().dots.size(); ++i) {
        const Vec3 p = r.subject().neutral_mm[r.subject().dots[i].vertex];
        const float d = std::fabs(p.x) + std::fabs(p.y - 10.0F);
        if (d < best && r.subject().dots[i].flags == 0) {
            best = d;
            centre = i;
        }
    }
    double previous = 1e9;
    for (const double angle : {0.0, 0.3, 0.6, 0.9}) {
        const Frame f = run(r, tracking(angle, 0.5));
        const auto& d = f.truth.dots[centre];
        ASSERT_TRUE(d.visible) << angle;
        EXPECT_LT(d.peak, previous) << angle;
        EXPECT_GT(d.peak, 0.0) << angle;
        previous = d.peak;
    }
    const Frame f0 = run(r, tracking(0.0, 0.5));
    const Frame f9 = run(r, tracking(0.9, 0.5));
    // cos² falloff and a smaller foreshortened image: 0.9 rad leaves 15..50 %.
    const double ratio = f9.truth.dots[centre].peak / f0.truth.dots[centre].peak;
    EXPECT_GT(ratio, 0.15);
    EXPECT_LT(ratio, 0.5);
}

TEST(Render, BackFacingDotsAreInvisible) {
    auto r = make(false);
    const Frame f = run(r, tracking(std::numbers::pi, 0.5));
    for (const auto& d : f.truth.dots) {
        EXPECT_FALSE(d.visible) << d.id;
        EXPECT_EQ(d.peak, 0.0);
    }
    const Frame side = run(r, tracking(std::numbers::pi / 2, 0.5));
    int visible = 0;
    for (const auto& d : side.truth.dots) {
        visible += d.visible ? 1 : 0;
    }
    EXPECT_GT(visible, 0);
    EXPECT_LT(visible, static_cast<int>(side.truth.dots.size()));
}

TEST(Render, BlinkHidesEyelidDots) {
    auto r = make(true);
    const Frame open = run(r, tracking(0, 0.5));
    const Frame blink = run(r, tracking(0, 2.15));  // dao: EyeBlinkLeft 0.94 here
    int lid_left = 0;
    for (std::size_t i = 0; i < r.subject().dots.size(); ++i) {
        const auto flags = r.subject().dots[i].flags;
        if ((flags & kDotLidLeft) != 0) {
            EXPECT_TRUE(open.truth.dots[i].visible) << i;
            EXPECT_FALSE(blink.truth.dots[i].visible) << i;
            ++lid_left;
        }
    }
    EXPECT_EQ(lid_left, 2);
    // Procedural subject: both eyes blink at 2.0..2.3 s.
    auto p = make(false);
    const Frame p_blink = run(p, tracking(0, 2.15));
    const Frame p_open = run(p, tracking(0, 1.0));
    for (std::size_t i = 0; i < p.subject().dots.size(); ++i) {
        if (p.subject().dots[i].flags != 0) {
            EXPECT_TRUE(p_open.truth.dots[i].visible);
            EXPECT_FALSE(p_blink.truth.dots[i].visible);
        }
    }
}

TEST(Render, TurntableAngleRotatesTheNose) {
    auto r = make(true);
    const auto& neutral = r.subject().neutral_mm;
    const Vec3 nose = *std::max_element(neutral.begin(), neutral.end(),
                                        [](const Vec3& a, const Vec3& b) { return a.z < b.z; });
    const CameraModel& cam = r.camera();
    for (const double angle : {0.0, 0.35, -0.35}) {
        RenderInput in;
        in.scene = SceneKind::kScan;
        in.exposure_us = 4000;
        in.photo_light = 1.0;
        in.turntable_angle_rad = angle;
        run(r, in);
        const double x = std::cos(angle) * nose.x + std::sin(angle) * nose.z;
        const double z = -std::sin(angle) * nose.x + std::cos(angle) * nose.z;
        const double depth = cam.distance_mm - z;
        const auto u = static_cast<int>(std::lround(cam.cx_px + cam.focal_px * x / depth));
        const auto v = static_cast<int>(std::lround(cam.cy_px - cam.focal_px * nose.y / depth));
        const float iz =
            r.inverse_depth()[static_cast<std::size_t>(v) * cam.width_px + static_cast<std::size_t>(u)];
        ASSERT_GT(iz, 0.0F) << angle;
        EXPECT_NEAR(1.0 / iz, depth, 3.0) << angle;
        // Positive angles turn the face towards +X, the camera's right.
        if (angle > 0) {
            EXPECT_GT(u, 330);
        } else if (angle < 0) {
            EXPECT_LT(u, 310);
        }
    }
}

TEST(Render, LineProjectorDrawsItsPlane) {
    auto r = make(true);
    RenderInput in;
    in.scene = SceneKind::kScan;
    in.exposure_us = 2000;
    in.line_light = 1.0;
    run(r, in);
    const CameraModel& cam = r.camera();
    const auto w = static_cast<int>(cam.width_px);
    const double a = SceneParams{}.line_projector_angle_rad;
    int rows_checked = 0;
    for (const int y : {150, 200, 240, 280}) {
        // Where the plane (through the axis and the projector) meets the
        // surface along this row, from the depth buffer.
        double crossing = -1;
        double previous_d = 0;
        for (int x = 0; x < w; ++x) {
            const float iz = r.inverse_depth()[static_cast<std::size_t>(y * w + x)];
            if (iz <= 1e-20F) {
                continue;
            }
            const double depth = 1.0 / iz;
            const double wx = (x - cam.cx_px) * depth / cam.focal_px;
            const double wz = cam.distance_mm - depth;
            const double d = std::cos(a) * wx - std::sin(a) * wz;
            if (x > 0 && previous_d < 0 && d >= 0 && crossing < 0) {
                crossing = x - d / (d - previous_d);
            }
            previous_d = d;
        }
        ASSERT_GT(crossing, 0) << y;
        const float* row = r.electrons().data() + static_cast<std::size_t>(y * w);
        const int peak_x = static_cast<int>(std::max_element(row, row + w) - row);
        EXPECT_NEAR(peak_x, crossing, 1.0) << y;
        EXPECT_GT(row[peak_x], 100.0F);
        EXPECT_LT(row[peak_x + 6], 0.05F * row[peak_x]);
        EXPECT_LT(row[peak_x - 6], 0.05F * row[peak_x]);
        ++rows_checked;
    }
    EXPECT_EQ(rows_checked, 4);
    in.line_light = 0;
    const Frame off = run(r, in);
    EXPECT_EQ(*std::max_element(off.pixels.begin(), off.pixels.end()), 0);
}

TEST(Render, SameSeedSameBytesOtherSeedOther) {
    auto r = make(false);
    RenderInput in = tracking(0.1, 0.7);
    in.photo_light = 0.5;
    in.noise_seed = 11;
    const Frame a = run(r, in);
    const Frame b = run(r, in);
    in.noise_seed = 12;
    const Frame c = run(r, in);
    EXPECT_EQ(a.pixels, b.pixels);
    EXPECT_NE(a.pixels, c.pixels);
}

TEST(Render, RgbRespectsStride) {
    auto r = make(false);
    RenderInput in;
    in.scene = SceneKind::kScan;
    in.format = RenderFormat::kRgb888;
    in.exposure_us = 4000;
    in.photo_light = 1.0;
    const std::size_t stride = 640 * 3 + 16;
    std::vector<std::uint8_t> px(stride * 480, 0xAB);
    r.render(in, px.data(), stride, nullptr);
    std::size_t lit = 0;
    for (std::size_t y = 0; y < 480; ++y) {
        for (std::size_t k = 640 * 3; k < stride; ++k) {
            ASSERT_EQ(px[y * stride + k], 0xAB);  // padding untouched
        }
        for (std::size_t k = 0; k < 640 * 3; ++k) {
            lit += px[y * stride + k] > 20 ? 1 : 0;
        }
    }
    EXPECT_GT(lit, 20000U);
}

TEST(CylindricalTruth, IctHead) {
    auto t = cylindrical_truth({EMASK_SIM_DATA_DIR, ""}, 360, 200);
    ASSERT_TRUE(t) << t.status().message();
    EXPECT_EQ(t->radius_mm.size(), 360U * 200U);
    EXPECT_EQ(t->rgb.size(), 360U * 200U * 3U);
    EXPECT_GT(t->y_step_mm, 0.0);
    auto s = load_subject(EMASK_SIM_DATA_DIR, "");
    const Vec3 nose = *std::max_element(s->neutral_mm.begin(), s->neutral_mm.end(),
                                        [](const Vec3& a, const Vec3& b) { return a.z < b.z; });
    const auto row = static_cast<std::size_t>(std::lround((t->y_top_mm - nose.y) / t->y_step_mm));
    const float at_nose = t->radius_mm[row * 360 + 0];
    const float at_cheek = t->radius_mm[row * 360 + 50];  // 50° to the subject's left
    EXPECT_NEAR(at_nose, nose.z, 3.0);
    EXPECT_GT(at_nose, at_cheek + 10.0F);
    EXPECT_GT(at_cheek, 50.0F);
    std::size_t hits = 0, coloured = 0;
    for (std::size_t i = 0; i < t->radius_mm.size(); ++i) {
        hits += t->radius_mm[i] > 0 ? 1 : 0;
        coloured += (t->rgb[i * 3] | t->rgb[i * 3 + 1] | t->rgb[i * 3 + 2]) != 0 ? 1 : 0;
    }
    EXPECT_GT(hits, t->radius_mm.size() * 8 / 10);
    EXPECT_GT(coloured, hits / 2);
}

TEST(CylindricalTruth, ProceduralEllipsoid) {
    auto t = cylindrical_truth({"", ""}, 360, 100);
    ASSERT_TRUE(t) << t.status().message();
    const auto row = static_cast<std::size_t>(std::lround(t->y_top_mm / t->y_step_mm));  // Y = 0
    EXPECT_NEAR(t->radius_mm[row * 360 + 90], 75.0, 1.5);                                // semi-axis along X
    EXPECT_NEAR(t->radius_mm[row * 360 + 180], 95.0, 1.5);  // along -Z (the back)
    EXPECT_FALSE(cylindrical_truth({"", ""}, 0, 10));
}

}  // namespace
}  // namespace emask::sim::render
