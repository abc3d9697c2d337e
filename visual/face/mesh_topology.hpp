// Surface topology of one face mesh for the FAP interpretation: edge adjacency, rims, distances
// measured along the surface and smooth normals. Vertices are joined only by the triangles, never
// by position: the closed lips of a neutral face touch without being one surface. Distances along
// the surface, not through space, keep the upper lip out of the lower lip's reach.
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

namespace m4f::visual::face {

class MeshTopology {
 public:
  MeshTopology(std::span<const glm::vec3> positions, std::span<const std::uint32_t> triangles);

  std::size_t vertex_count() const { return vertex_count_; }

  // Shortest edge-path length from the nearest of `sources` to every vertex, with paths no longer
  // than `limit` (farther vertices get +inf).
  std::vector<float> surface_distance(std::span<const std::uint32_t> sources, float limit) const;

  bool on_rim(std::uint32_t vertex) const { return boundary_next_[vertex] != UINT32_MAX; }
  // The boundary loop (hole rim) through `vertex`, in walking order starting at it; empty if the
  // vertex is on no boundary.
  std::vector<std::uint32_t> boundary_loop(std::uint32_t vertex) const;

  // Area-weighted vertex normals of `positions`.
  void smooth_normals(std::span<const glm::vec3> positions, std::span<glm::vec3> normals) const;

 private:
  struct Edge {
    std::uint32_t to;
    float length;
  };
  std::size_t vertex_count_;
  std::vector<std::uint32_t> triangles_;
  std::vector<std::uint32_t> edge_start_;     // CSR adjacency
  std::vector<Edge> edges_;
  std::vector<std::uint32_t> boundary_next_;  // next vertex along a rim, or UINT32_MAX
};

}  // namespace m4f::visual::face
