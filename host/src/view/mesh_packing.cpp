#include "view/mesh_packing.hpp"

#include <cmath>

namespace emask::host::view {

namespace {

float finite_or_zero(float v) { return std::isfinite(v) ? v : 0.0F; }

}  // namespace

std::size_t pack_vertices(const model::Mesh& mesh, std::vector<float>& out) {
    const std::size_t n = mesh.position_mm.size();
    out.resize(n * kFloatsPerVertex);
    float* w = out.data();
    for (std::size_t i = 0; i < n; ++i, w += kFloatsPerVertex) {
        const cv::Vec3f& p = mesh.position_mm[i];
        const cv::Vec3f nrm = i < mesh.normal.size() ? mesh.normal[i] : cv::Vec3f(0, 0, 1);
        const cv::Vec2f uv = i < mesh.uv.size() ? mesh.uv[i] : cv::Vec2f(0, 0);
        for (int k = 0; k < 3; ++k) {
            w[k] = finite_or_zero(p[k]);
            w[kNormalOffsetFloats + static_cast<std::size_t>(k)] = finite_or_zero(nrm[k]);
        }
        w[kUvOffsetFloats] = finite_or_zero(uv[0]);
        w[kUvOffsetFloats + 1] = finite_or_zero(uv[1]);
    }
    return n;
}

std::size_t pack_triangles(const model::Mesh& mesh, std::vector<std::uint32_t>& out) {
    out.clear();
    out.reserve(mesh.triangles.size() * 3);
    const auto n = static_cast<long long>(mesh.position_mm.size());
    for (const cv::Vec3i& t : mesh.triangles) {
        bool valid = true;
        for (int k = 0; k < 3; ++k) valid = valid && t[k] >= 0 && t[k] < n;
        if (!valid) continue;
        for (int k = 0; k < 3; ++k) out.push_back(static_cast<std::uint32_t>(t[k]));
    }
    return out.size() / 3;
}

}  // namespace emask::host::view
