// From a snapshot's warped mesh to what the GPU draws: one interleaved vertex
// array rewritten per new snapshot, and the triangle indices uploaded once.
// The warp moves positions, normals AND texture coordinates (the inverse
// mapping re-samples uv, docs/host-warp.md), so all three are per snapshot.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "model/mesh.hpp"

namespace emask::host::view {

// Per vertex: position_mm xyz, normal xyz, uv (8 floats, 32 bytes).
inline constexpr std::size_t kFloatsPerVertex = 8;
inline constexpr std::size_t kNormalOffsetFloats = 3;
inline constexpr std::size_t kUvOffsetFloats = 6;

// Writes mesh.position_mm.size() vertices into `out` (resized, so a buffer
// reused across snapshots of one mesh does not reallocate). A vertex without
// a normal gets (0, 0, 1) and one without a uv gets (0, 0); a non-finite
// coordinate becomes 0 (the GPU must not see NaN). Returns the vertex count.
std::size_t pack_vertices(const model::Mesh& mesh, std::vector<float>& out);

// Three indices per triangle whose three vertices exist
// (0 <= index < vertex_count); other triangles are dropped, not drawn
// wrongly. Returns the triangle count kept.
std::size_t pack_triangles(const model::Mesh& mesh, std::vector<std::uint32_t>& out);

}  // namespace emask::host::view
