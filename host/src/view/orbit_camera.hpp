// The viewer's orbit camera: the head turns about a target point (its
// neutral bounding-box centre) under the mouse, as `emask render --view
// YAW,PITCH` turns it (render/rasterizer.hpp: rotation = pitch · yaw, yaw 0
// = face on, the camera on +Z looking down −z). Matrices are column-major,
// as OpenGL takes them.
#pragma once

#include <array>

#include <opencv2/core.hpp>

#include "model/mesh.hpp"

namespace emask::host::view {

using Mat4 = std::array<float, 16>;  // column-major: element (row r, column c) at [c * 4 + r]

Mat4 identity4() noexcept;
Mat4 multiply(const Mat4& a, const Mat4& b) noexcept;  // a · b
cv::Vec4f transform(const Mat4& m, const cv::Vec4f& v) noexcept;

struct OrbitCamera {
    double yaw_deg = 0;    // turns the head: 0 = face on, positive turns it to its left
    double pitch_deg = 0;  // positive looks down on the head (clamped to ±kMaxPitchDeg)
    double distance_mm = 500;
    cv::Vec3d target_mm{0, 0, 0};  // subject frame
    double fov_deg = 30;           // vertical

    static constexpr double kMaxPitchDeg = 85;
    static constexpr double kDegPerPx = 0.4;     // mouse drag
    static constexpr double kZoomPerStep = 0.9;  // distance factor per scroll step

    // Looks at the mesh's bounding-box centre from a distance at which its
    // bounding sphere fills the vertical field of view (face on). An empty
    // mesh or one without a finite position gives the default camera.
    static OrbitCamera fit(const model::Mesh& mesh, double fov_deg = 30);

    // Mouse drag by (dx, dy) px: dx turns (yaw), dy tilts (pitch, clamped).
    void drag(double dx_px, double dy_px) noexcept;
    // Scroll: positive steps move closer; the distance stays within
    // [0.05, 20] × `fit_distance_mm` when that is set (> 0).
    void zoom(double steps) noexcept;

    // Subject → view space (x right, y up, camera at the origin looking down −z).
    Mat4 view_matrix() const noexcept;
    // Perspective with near/far planes bracketing the target at distance_mm
    // (near = distance / 20, far = distance × 4); aspect = width / height (> 0,
    // else 1).
    Mat4 projection_matrix(double aspect) const noexcept;

    double fit_distance_mm = 0;  // the distance fit() chose (the zoom range's reference)
};

}  // namespace emask::host::view
