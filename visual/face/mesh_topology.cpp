#include "visual/face/mesh_topology.hpp"

#include <algorithm>
#include <functional>
#include <limits>
#include <queue>
#include <unordered_map>
#include <utility>

#include <glm/geometric.hpp>

namespace m4f::visual::face {

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

}  // namespace

MeshTopology::MeshTopology(std::span<const glm::vec3> positions, std::span<const std::uint32_t> triangles)
    : vertex_count_(positions.size()), triangles_(triangles.begin(), triangles.end()) {
  const std::size_t vertices = vertex_count_;
  // Directed edges of the triangles; an edge whose reverse is missing is on a rim.
  std::unordered_map<std::uint64_t, int> directed;
  auto key = [](std::uint32_t a, std::uint32_t b) { return (std::uint64_t(a) << 32) | b; };
  for (std::size_t t = 0; t + 2 < triangles_.size(); t += 3) {
    for (int k = 0; k < 3; ++k) ++directed[key(triangles_[t + k], triangles_[t + (k + 1) % 3])];
  }
  std::vector<std::vector<std::uint32_t>> neighbours(vertices);
  boundary_next_.assign(vertices, kNone);
  for (const auto& [edge, count] : directed) {
    const auto a = std::uint32_t(edge >> 32), b = std::uint32_t(edge & 0xffffffffu);
    if (a == b) continue;
    neighbours[a].push_back(b);
    neighbours[b].push_back(a);
    if (!directed.contains(key(b, a)) && boundary_next_[a] == kNone) boundary_next_[a] = b;
  }
  edge_start_.assign(vertices + 1, 0);
  for (std::size_t v = 0; v < vertices; ++v) {
    auto& list = neighbours[v];
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
    edge_start_[v + 1] = edge_start_[v] + std::uint32_t(list.size());
  }
  edges_.reserve(edge_start_.back());
  for (std::size_t v = 0; v < vertices; ++v) {
    for (const std::uint32_t to : neighbours[v]) {
      edges_.push_back({to, glm::distance(positions[v], positions[to])});
    }
  }
}

std::vector<float> MeshTopology::surface_distance(std::span<const std::uint32_t> sources, float limit) const {
  constexpr float kFar = std::numeric_limits<float>::infinity();
  std::vector<float> distance(vertex_count_, kFar);
  using Item = std::pair<float, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (const std::uint32_t source : sources) {
    distance[source] = 0;
    queue.push({0.0f, source});
  }
  while (!queue.empty()) {
    const auto [reached, v] = queue.top();
    queue.pop();
    if (reached > distance[v]) continue;
    for (std::uint32_t e = edge_start_[v]; e < edge_start_[v + 1]; ++e) {
      const float through = reached + edges_[e].length;
      if (through <= limit && through < distance[edges_[e].to]) {
        distance[edges_[e].to] = through;
        queue.push({through, edges_[e].to});
      }
    }
  }
  return distance;
}

std::vector<std::uint32_t> MeshTopology::boundary_loop(std::uint32_t vertex) const {
  std::vector<std::uint32_t> loop;
  if (boundary_next_[vertex] == kNone) return loop;
  loop.push_back(vertex);
  // A rim visits each vertex once; the bound stops a pinched rim from cycling.
  for (std::uint32_t at = boundary_next_[vertex]; at != vertex && at != kNone && loop.size() <= vertex_count_;
       at = boundary_next_[at]) {
    loop.push_back(at);
  }
  return loop;
}

void MeshTopology::smooth_normals(std::span<const glm::vec3> positions, std::span<glm::vec3> normals) const {
  std::fill(normals.begin(), normals.end(), glm::vec3(0));
  for (std::size_t t = 0; t + 2 < triangles_.size(); t += 3) {
    const std::uint32_t a = triangles_[t], b = triangles_[t + 1], c = triangles_[t + 2];
    // The cross product's length is twice the area: larger triangles weigh more.
    const glm::vec3 n = glm::cross(positions[b] - positions[a], positions[c] - positions[a]);
    normals[a] += n;
    normals[b] += n;
    normals[c] += n;
  }
  for (std::size_t v = 0; v < normals.size(); ++v) {
    const glm::vec3 n = normals[v];
    const float length = glm::length(n);
    normals[v] = length > 0 ? n / length : glm::vec3(0, 0, 1);
  }
}

}  // namespace m4f::visual::face
