#include "view/orbit_camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace emask::host::view {

namespace {

constexpr double kPi = 3.14159265358979323846;

double radians(double deg) { return deg * kPi / 180.0; }

}  // namespace

Mat4 identity4() noexcept {
    Mat4 m{};
    m[0] = m[5] = m[10] = m[15] = 1.0F;
    return m;
}

Mat4 multiply(const Mat4& a, const Mat4& b) noexcept {
    Mat4 out{};
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) {
            float sum = 0;
            for (int k = 0; k < 4; ++k)
                sum += a[static_cast<std::size_t>(k * 4 + r)] * b[static_cast<std::size_t>(c * 4 + k)];
            out[static_cast<std::size_t>(c * 4 + r)] = sum;
        }
    return out;
}

cv::Vec4f transform(const Mat4& m, const cv::Vec4f& v) noexcept {
    cv::Vec4f out(0, 0, 0, 0);
    for (int r = 0; r < 4; ++r)
        for (int k = 0; k < 4; ++k) out[r] += m[static_cast<std::size_t>(k * 4 + r)] * v[k];
    return out;
}

OrbitCamera OrbitCamera::fit(const model::Mesh& mesh, double fov_deg) {
    OrbitCamera cam;
    cam.fov_deg = (std::isfinite(fov_deg) && fov_deg > 1 && fov_deg < 170) ? fov_deg : 30;
    cv::Vec3d lo(std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                 std::numeric_limits<double>::max());
    cv::Vec3d hi = -lo;
    bool any = false;
    for (const cv::Vec3f& p : mesh.position_mm) {
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], static_cast<double>(p[k]));
            hi[k] = std::max(hi[k], static_cast<double>(p[k]));
        }
        any = true;
    }
    if (!any) {
        cam.fit_distance_mm = cam.distance_mm;
        return cam;
    }
    cam.target_mm = (lo + hi) * 0.5;
    const double radius_mm = std::max(1.0, 0.5 * cv::norm(hi - lo));
    // The sphere's tangent cone has half-angle fov/2: d = r / sin(fov/2);
    // 5 % margin so the silhouette does not touch the frame.
    cam.distance_mm = 1.05 * radius_mm / std::sin(radians(cam.fov_deg) / 2);
    cam.fit_distance_mm = cam.distance_mm;
    return cam;
}

void OrbitCamera::drag(double dx_px, double dy_px) noexcept {
    if (std::isfinite(dx_px)) yaw_deg = std::remainder(yaw_deg + dx_px * kDegPerPx, 360.0);
    if (std::isfinite(dy_px))
        pitch_deg = std::clamp(pitch_deg + dy_px * kDegPerPx, -kMaxPitchDeg, kMaxPitchDeg);
}

void OrbitCamera::zoom(double steps) noexcept {
    if (!std::isfinite(steps)) return;
    distance_mm *= std::pow(kZoomPerStep, steps);
    if (fit_distance_mm > 0)
        distance_mm = std::clamp(distance_mm, 0.05 * fit_distance_mm, 20 * fit_distance_mm);
}

Mat4 OrbitCamera::view_matrix() const noexcept {
    const double yaw = radians(yaw_deg);
    const double pitch = radians(pitch_deg);
    const double cy = std::cos(yaw);
    const double sy = std::sin(yaw);
    const double cp = std::cos(pitch);
    const double sp = std::sin(pitch);
    // R = R_pitch · R_yaw (the rasterizer's rotation_of), rows of R:
    const double r[3][3] = {{cy, 0, sy}, {sp * sy, cp, -sp * cy}, {-cp * sy, sp, cp * cy}};
    Mat4 m = identity4();
    for (int row = 0; row < 3; ++row) {
        double t = 0;
        for (int k = 0; k < 3; ++k) {
            m[static_cast<std::size_t>(k * 4 + row)] = static_cast<float>(r[row][k]);
            t -= r[row][k] * target_mm[k];
        }
        // View = R (p − target) − (0, 0, distance).
        m[static_cast<std::size_t>(12 + row)] = static_cast<float>(row == 2 ? t - distance_mm : t);
    }
    return m;
}

Mat4 OrbitCamera::projection_matrix(double aspect) const noexcept {
    if (!std::isfinite(aspect) || aspect <= 0) aspect = 1;
    const double d = std::isfinite(distance_mm) && distance_mm > 0 ? distance_mm : 500;
    const double near_mm = d / 20;
    const double far_mm = d * 4;
    const double f = 1.0 / std::tan(radians(fov_deg) / 2);
    Mat4 m{};
    m[0] = static_cast<float>(f / aspect);
    m[5] = static_cast<float>(f);
    m[10] = static_cast<float>((far_mm + near_mm) / (near_mm - far_mm));
    m[11] = -1.0F;
    m[14] = static_cast<float>(2 * far_mm * near_mm / (near_mm - far_mm));
    return m;
}

}  // namespace emask::host::view
