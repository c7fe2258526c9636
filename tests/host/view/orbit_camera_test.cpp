// The orbit camera's matrices against points whose projection is known.
#include <cmath>

#include <gtest/gtest.h>

#include "view/orbit_camera.hpp"

namespace emask::host::view {
namespace {

cv::Vec3f ndc(const Mat4& mvp, const cv::Vec3f& p) {
    const cv::Vec4f c = transform(mvp, cv::Vec4f(p[0], p[1], p[2], 1));
    return {c[0] / c[3], c[1] / c[3], c[2] / c[3]};
}

model::Mesh box_mesh(const cv::Vec3f& lo, const cv::Vec3f& hi) {
    model::Mesh m;
    m.position_mm = {lo, hi, {lo[0], hi[1], lo[2]}};
    return m;
}

TEST(OrbitCamera, MultiplyAndTransformFollowColumnMajorOrder) {
    Mat4 a = identity4();
    a[12] = 5;  // translate x by 5 (column 3, row 0)
    Mat4 b = identity4();
    b[0] = 2;  // scale x by 2
    const cv::Vec4f p = transform(multiply(a, b), cv::Vec4f(1, 1, 1, 1));
    EXPECT_FLOAT_EQ(p[0], 7);  // scale first, then translate
    EXPECT_FLOAT_EQ(p[1], 1);
    const cv::Vec4f q = transform(multiply(b, a), cv::Vec4f(1, 1, 1, 1));
    EXPECT_FLOAT_EQ(q[0], 12);
}

TEST(OrbitCamera, FitLooksAtTheBoxCentreAndHoldsItInTheFieldOfView) {
    const OrbitCamera cam = OrbitCamera::fit(box_mesh({-80, -100, -90}, {80, 140, 90}));
    EXPECT_NEAR(cam.target_mm[0], 0, 1e-9);
    EXPECT_NEAR(cam.target_mm[1], 20, 1e-9);
    EXPECT_NEAR(cam.target_mm[2], 0, 1e-9);
    const double radius = 0.5 * std::sqrt(160.0 * 160 + 240.0 * 240 + 180.0 * 180);
    EXPECT_NEAR(cam.distance_mm, 1.05 * radius / std::sin(15.0 * 3.14159265358979 / 180), 1e-6);
    EXPECT_DOUBLE_EQ(cam.fit_distance_mm, cam.distance_mm);
    const Mat4 mvp = multiply(cam.projection_matrix(1.0), cam.view_matrix());
    const cv::Vec3f centre = ndc(mvp, {0, 20, 0});
    EXPECT_NEAR(centre[0], 0, 1e-5);
    EXPECT_NEAR(centre[1], 0, 1e-5);
    EXPECT_GT(centre[2], -1);  // between the near and far planes
    EXPECT_LT(centre[2], 1);
    // Every corner of the box is inside the frame, and the box is not tiny.
    float max_extent = 0;
    for (float x : {-80.0F, 80.0F})
        for (float y : {-100.0F, 140.0F})
            for (float z : {-90.0F, 90.0F}) {
                const cv::Vec3f c = ndc(mvp, {x, y, z});
                EXPECT_GT(c[0], -1);
                EXPECT_LT(c[0], 1);
                EXPECT_GT(c[1], -1);
                EXPECT_LT(c[1], 1);
                max_extent = std::max(max_extent, std::abs(c[1]));
            }
    EXPECT_GT(max_extent, 0.5F);
}

TEST(OrbitCamera, FaceOnTheFrontIsNearerAndYawTurnsItAsTheRasterizer) {
    OrbitCamera cam;
    cam.distance_mm = 500;
    cam.target_mm = {0, 0, 0};
    Mat4 view = cam.view_matrix();
    // θ = 0 faces +Z: the face point is 100 mm nearer the camera than the centre.
    EXPECT_NEAR(transform(view, cv::Vec4f(0, 0, 100, 1))[2], -400, 1e-3);
    EXPECT_NEAR(transform(view, cv::Vec4f(0, 0, 0, 1))[2], -500, 1e-3);
    // +x is to the right on screen.
    EXPECT_NEAR(transform(view, cv::Vec4f(10, 0, 0, 1))[0], 10, 1e-4);
    // Yaw 90: R_yaw maps +Z to +X (x' = cos·x + sin·z): the face is seen on the right.
    cam.yaw_deg = 90;
    view = cam.view_matrix();
    const cv::Vec4f face = transform(view, cv::Vec4f(0, 0, 100, 1));
    EXPECT_NEAR(face[0], 100, 1e-3);
    EXPECT_NEAR(face[2], -500, 1e-3);
    // Pitch 90 would look straight down; positive pitch brings +Y towards the camera.
    cam.yaw_deg = 0;
    cam.pitch_deg = 30;
    view = cam.view_matrix();
    const cv::Vec4f top = transform(view, cv::Vec4f(0, 100, 0, 1));
    EXPECT_NEAR(top[2], -500 + 100 * std::sin(30 * 3.14159265358979 / 180), 1e-3);
    EXPECT_NEAR(top[1], 100 * std::cos(30 * 3.14159265358979 / 180), 1e-3);
}

TEST(OrbitCamera, DragTurnsAndClampsPitchZoomStaysInRange) {
    OrbitCamera cam = OrbitCamera::fit(box_mesh({-50, -50, -50}, {50, 50, 50}));
    cam.drag(100, 0);
    EXPECT_NEAR(cam.yaw_deg, 100 * OrbitCamera::kDegPerPx, 1e-9);
    cam.drag(0, 10000);
    EXPECT_DOUBLE_EQ(cam.pitch_deg, OrbitCamera::kMaxPitchDeg);
    cam.drag(0, -100000);
    EXPECT_DOUBLE_EQ(cam.pitch_deg, -OrbitCamera::kMaxPitchDeg);
    cam.drag(std::nan(""), std::nan(""));
    EXPECT_DOUBLE_EQ(cam.pitch_deg, -OrbitCamera::kMaxPitchDeg);
    const double fit = cam.fit_distance_mm;
    cam.zoom(1);
    EXPECT_NEAR(cam.distance_mm, fit * OrbitCamera::kZoomPerStep, 1e-9);
    cam.zoom(1000);
    EXPECT_NEAR(cam.distance_mm, 0.05 * fit, 1e-9);
    cam.zoom(-1000);
    EXPECT_NEAR(cam.distance_mm, 20 * fit, 1e-9);
}

TEST(OrbitCamera, EmptyOrNonFiniteMeshGivesTheDefaultCamera) {
    model::Mesh m;
    m.position_mm = {{std::nanf(""), 0, 0}};
    const OrbitCamera cam = OrbitCamera::fit(m);
    EXPECT_DOUBLE_EQ(cam.distance_mm, 500);
    EXPECT_DOUBLE_EQ(cam.target_mm[0], 0);
    const Mat4 p = cam.projection_matrix(-3);  // a bad aspect counts as 1
    EXPECT_FLOAT_EQ(p[0], p[5]);
}

}  // namespace
}  // namespace emask::host::view
