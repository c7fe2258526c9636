// Draws the warped, textured head with OpenGL 3.3 core: one vertex buffer of
// positions + normals + uv rewritten per new snapshot (glBufferSubData, no
// reallocation while the vertex count stays), the triangle indices uploaded
// once, the head's texture once, and a Lambert shader lit from the viewer
// (as `emask render`: shade = min(1, ambient + max(0, n·l))).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "model/mesh.hpp"
#include "view/orbit_camera.hpp"

namespace emask::host::view {

class HeadRenderer {
public:
    HeadRenderer() = default;
    HeadRenderer(const HeadRenderer&) = delete;
    HeadRenderer& operator=(const HeadRenderer&) = delete;
    ~HeadRenderer();

    // Compiles the shaders and makes the buffers; needs a current GL 3.3
    // context. Returns the compiler/linker log on failure.
    std::optional<std::string> init();
    // BGR8 (the feed's texture; u repeats, v clamps); empty or another type =
    // uniform grey.
    void set_texture(const cv::Mat& bgr);
    // Rewrites the vertex buffer from the mesh; the indices too when the
    // vertex or triangle count changed (the first snapshot, or a new feed).
    void update(const model::Mesh& mesh);
    // Draws into the current viewport (depth-tested, back faces culled).
    void draw(const Mat4& view, const Mat4& projection) const;

    std::size_t vertex_count() const noexcept { return vertex_count_; }
    std::size_t triangle_count() const noexcept { return triangle_count_; }

private:
    unsigned program_ = 0;
    unsigned vao_ = 0;
    unsigned vbo_ = 0;
    unsigned ibo_ = 0;
    unsigned texture_ = 0;
    int mvp_location_ = -1;
    int view_location_ = -1;
    int sampler_location_ = -1;
    std::size_t vertex_count_ = 0;
    std::size_t triangle_count_ = 0;
    std::size_t source_triangles_ = 0;  // mesh.triangles.size() at the last index upload
    std::vector<float> vertices_;
    std::vector<std::uint32_t> indices_;
};

}  // namespace emask::host::view
