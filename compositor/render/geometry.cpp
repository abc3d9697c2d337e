// Tessellation of the geometry nodes (VRML97 §6.4 Box, §6.9 Cone, §6.12 Cylinder, §6.16
// ElevationGrid, §6.18 Extrusion, §6.23 IndexedFaceSet, §6.24 IndexedLineSet, §6.36 PointSet,
// §6.44 Sphere; 14496-1 §9.4.2 Rectangle, Circle, Curve2D, IndexedFaceSet2D, IndexedLineSet2D,
// PointSet2D). Faces of every polygonal node go through one PolygonSet, so winding, creaseAngle
// normals, triangulation and the per-corner attribute split are written once.
#include "compositor/render/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <optional>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "compositor/render/node_kind.hpp"

namespace m4f::compositor {
namespace {

using bifs::Node;
using bifs::NodePtr;
using systems::Errc;
using systems::Result;

constexpr double kPi = std::numbers::pi;
constexpr std::size_t kMaxWarningLines = 64;
constexpr int kMaxProtoDepth = 32;

// --- The node being built -----------------------------------------------------------------

class Context {
 public:
  Context(const GeometryOptions& options, GeometryResult& result, std::string_view node_name)
      : options_(options), result_(result), node_name_(node_name) {}

  const GeometryOptions& options() const { return options_; }
  Mesh& mesh() { return result_.mesh; }
  GeometryResult& result() { return result_; }
  const std::string& node_name() const { return node_name_; }

  void warn(const std::string& message) {
    if (result_.warnings.size() < kMaxWarningLines) result_.warnings.push_back(node_name_ + ": " + message);
    else ++suppressed_;
  }
  // LimitExceeded when `count` vertices would pass options.max_vertices.
  Result<void> check_vertices(std::uint64_t count, std::string_view what) const {
    if (count <= options_.max_vertices) return {};
    return systems::make_error(Errc::LimitExceeded,
                               std::string(what) + " needs " + std::to_string(count) + " vertices, the limit is " +
                                   std::to_string(options_.max_vertices),
                               systems::Error::kNoOffset, node_name_);
  }
  void finish() {
    if (suppressed_ > 0)
      result_.warnings.push_back(node_name_ + ": " + std::to_string(suppressed_) + " more warnings");
  }

 private:
  const GeometryOptions& options_;
  GeometryResult& result_;
  std::string node_name_;
  std::uint64_t suppressed_ = 0;
};

// --- Field access ---------------------------------------------------------------------------

// A PROTO instance renders as the first node of its body (VRML97 §4.8.3).
const Node* resolve(const Node* node, std::vector<const Node*>* sources) {
  for (int depth = 0; node != nullptr && node->is_proto_instance(); ++depth) {
    if (depth == kMaxProtoDepth || node->instance_body().empty()) return nullptr;
    node = node->instance_body().front().get();
    if (sources != nullptr) sources->push_back(node);
  }
  return node;
}

const Node* child(const Node& node, std::string_view field, GeometryResult& result) {
  const NodePtr* value = node.get_if<NodePtr>(field);
  if (value == nullptr || *value == nullptr) return nullptr;
  result.sources.push_back(value->get());
  return resolve(value->get(), &result.sources);
}

template <class T>
T value_or(const Node& node, std::string_view field, T fallback) {
  const T* value = node.get_if<T>(field);
  return value != nullptr ? *value : fallback;
}

template <class T>
const std::vector<T>& list(const Node* node, std::string_view field) {
  static const std::vector<T> kEmpty;
  if (node == nullptr) return kEmpty;
  const auto* value = node->get_if<std::vector<T>>(field);
  return value != nullptr ? *value : kEmpty;
}

// 2-D indexed sets with no coordIndex use their points in order, as one face or polyline (GPAC's
// reading of 14496-1 §9.4.2, decision C8).
std::vector<std::int32_t> coord_index_of(const Node& node, bool two_d, std::size_t point_count) {
  const auto& index = list<std::int32_t>(&node, "coordIndex");
  if (!index.empty() || !two_d) return index;
  std::vector<std::int32_t> in_order(point_count);
  for (std::size_t i = 0; i < point_count; ++i) in_order[i] = std::int32_t(i);
  return in_order;
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(float v) { return std::isfinite(v); }

glm::vec3 to_vec3(const bifs::Vec3f& v) { return {v.x, v.y, v.z}; }
glm::vec3 to_vec3(const bifs::Vec2f& v) { return {v.x, v.y, 0.0f}; }
glm::vec4 to_color(const bifs::Color& c) { return {c.r, c.g, c.b, 1.0f}; }

std::vector<glm::vec3> coordinates_3d(const Node* coord) {
  std::vector<glm::vec3> points;
  for (const bifs::Vec3f& p : list<bifs::Vec3f>(coord, "point")) points.push_back(to_vec3(p));
  return points;
}
std::vector<glm::vec3> coordinates_2d(const Node* coord) {
  std::vector<glm::vec3> points;
  for (const bifs::Vec2f& p : list<bifs::Vec2f>(coord, "point")) points.push_back(to_vec3(p));
  return points;
}
std::vector<glm::vec4> colors_of(const Node* color) {
  std::vector<glm::vec4> colors;
  for (const bifs::Color& c : list<bifs::Color>(color, "color")) colors.push_back(to_color(c));
  return colors;
}

glm::dvec3 normalized_or(const glm::dvec3& v, const glm::dvec3& fallback) {
  const double length = glm::length(v);
  return length > 0.0 && std::isfinite(length) ? v / length : fallback;
}

// A Normal vector as a corner's normal: unit length, +z when it has none.
glm::vec3 given_normal(const bifs::Vec3f& n) { return glm::vec3(normalized_or(glm::dvec3(to_vec3(n)), glm::dvec3(0, 0, 1))); }

void compute_bounds(Mesh& mesh) {
  bool any = false;
  for (const glm::vec3& p : mesh.positions) {
    if (!finite(p)) continue;
    mesh.bounds_min = any ? glm::min(mesh.bounds_min, p) : p;
    mesh.bounds_max = any ? glm::max(mesh.bounds_max, p) : p;
    any = true;
  }
}

// --- Triangulation of one polygon -----------------------------------------------------------

// Ear clipping of a polygon given in 2-D, counter-clockwise (the projection on the plane of its
// Newell normal). Appends triangles as local index triples. Collinear vertices are dropped
// without a triangle; when no ear is left (a self-intersecting outline) or the node's budget is
// spent, what remains is fanned.
void ear_clip(const std::vector<glm::dvec2>& points, std::vector<std::uint32_t>& triangles, std::uint64_t& budget,
              bool& fell_back) {
  const std::size_t count = points.size();
  std::vector<std::uint32_t> prev(count), next(count);
  for (std::size_t i = 0; i < count; ++i) {
    prev[i] = std::uint32_t((i + count - 1) % count);
    next[i] = std::uint32_t((i + 1) % count);
  }
  auto cross = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const glm::dvec2 u = points[b] - points[a], v = points[c] - points[b];
    return u.x * v.y - u.y * v.x;
  };
  auto inside = [&](const glm::dvec2& p, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    auto side = [&](const glm::dvec2& s, const glm::dvec2& e) { return (e.x - s.x) * (p.y - s.y) - (e.y - s.y) * (p.x - s.x); };
    return side(points[a], points[b]) >= 0 && side(points[b], points[c]) >= 0 && side(points[c], points[a]) >= 0;
  };
  auto is_ear = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    for (std::uint32_t v = next[c]; v != a; v = next[v]) {
      if (budget == 0) return false;
      --budget;
      const glm::dvec2& p = points[v];
      if (p == points[a] || p == points[b] || p == points[c]) continue;
      if (inside(p, a, b, c)) return false;
    }
    return true;
  };
  std::size_t remaining = count;
  std::uint32_t current = 0;
  std::size_t misses = 0;
  while (remaining > 3) {
    if (misses > remaining || budget == 0) {
      fell_back = true;
      break;
    }
    --budget;  // every step, so that reflex runs cost too
    const std::uint32_t a = prev[current], b = current, c = next[current];
    const double turn = cross(a, b, c);
    const double scale = glm::length(points[b] - points[a]) * glm::length(points[c] - points[b]);
    const bool collinear = std::abs(turn) <= 1e-12 * scale;
    if (collinear || (turn > 0 && is_ear(a, b, c))) {
      if (!collinear) triangles.insert(triangles.end(), {a, b, c});
      next[a] = c;
      prev[c] = a;
      --remaining;
      current = c;
      misses = 0;
    } else {
      current = c;
      ++misses;
    }
  }
  // A last triangle that turns the wrong way is left of a self-intersecting outline.
  if (remaining == 3 && !fell_back && cross(prev[current], current, next[current]) < 0) fell_back = true;
  // The last triangle, or the fan of what is left.
  const std::uint32_t first = current;
  for (std::uint32_t v = next[first]; next[v] != first; v = next[v]) triangles.insert(triangles.end(), {first, v, next[v]});
}

// Newell's normal of a polygon: twice its area along the normal (Newell's method).
glm::dvec3 newell_normal(const std::vector<glm::dvec3>& points) {
  glm::dvec3 normal(0.0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::dvec3& a = points[i];
    const glm::dvec3& b = points[(i + 1) % points.size()];
    normal.x += (a.y - b.y) * (a.z + b.z);
    normal.y += (a.z - b.z) * (a.x + b.x);
    normal.z += (a.x - b.x) * (a.y + b.y);
  }
  return normal;
}

// What becomes of a face, from its points alone (emit_polygons).
enum class FaceState : std::uint8_t { Drawn, TooFewCorners, NotFinite, TooLarge, NoArea };

// `normal` is the face's Newell normal when it is drawn.
FaceState classify_face(const std::vector<glm::dvec3>& points, bool all_finite, glm::dvec3& normal) {
  if (points.size() < 3) return FaceState::TooFewCorners;
  if (!all_finite) return FaceState::NotFinite;
  normal = newell_normal(points);
  if (!finite(normal)) return FaceState::TooLarge;
  if (normal == glm::dvec3(0.0)) return FaceState::NoArea;
  return FaceState::Drawn;
}

// Projects `points` on the plane of `normal` so that they wind counter-clockwise around it.
std::vector<glm::dvec2> project(const std::vector<glm::dvec3>& points, const glm::dvec3& normal) {
  const glm::dvec3 n = glm::normalize(normal);
  const glm::dvec3 axis = std::abs(n.x) < 0.5 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 u = glm::normalize(glm::cross(n, axis));
  const glm::dvec3 v = glm::cross(n, u);
  std::vector<glm::dvec2> projected;
  projected.reserve(points.size());
  for (const glm::dvec3& p : points) projected.emplace_back(glm::dot(p, u), glm::dot(p, v));
  return projected;
}

// --- Polygon sets: what IndexedFaceSet, ElevationGrid and Extrusion reduce to ---------------

struct Corner {
  std::uint32_t position = 0;
  std::int32_t normal = -1;    // into PolygonSet::normals
  std::int32_t color = -1;     // into PolygonSet::colors
  std::int32_t texcoord = -1;  // into PolygonSet::texcoords
};

struct PolygonSet {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  // given normals (normalised), when given_normals
  std::vector<glm::vec4> colors;
  std::vector<glm::vec2> texcoords;
  std::vector<Corner> corners;
  std::vector<std::uint32_t> face_ends;  // face f holds corners [face_ends[f-1], face_ends[f])
  std::vector<std::uint32_t> face_labels;  // the face's number in the node, for warnings
  bool lit = true;                       // normals are output (3-D)
  bool given_normals = false;
  bool has_colors = false;
  bool has_texcoords = false;
  bool convex = true;
  bool ccw = true;
  bool face_up = false;  // 2-D: every face is turned to face +z
  bool outline = false;  // 2-D: each face border into outline_indices
  float crease_angle = 0.0f;

  void end_face(std::size_t label) {
    face_ends.push_back(std::uint32_t(corners.size()));
    face_labels.push_back(std::uint32_t(label));
  }
  void end_face() { end_face(face_ends.size()); }
  std::size_t face_count() const { return face_ends.size(); }
  std::size_t face_begin(std::size_t f) const { return f == 0 ? 0 : face_ends[f - 1]; }
};

struct VertexKey {
  std::uint32_t position;
  std::uint32_t normal[3];
  std::int32_t color;
  std::int32_t texcoord;
  bool operator==(const VertexKey&) const = default;
};
struct VertexKeyHash {
  std::size_t operator()(const VertexKey& key) const {
    std::uint64_t h = key.position;
    for (std::uint32_t word : {key.normal[0], key.normal[1], key.normal[2], std::uint32_t(key.color), std::uint32_t(key.texcoord)})
      h = (h ^ word) * 0x100000001B3ull + (h >> 29);
    return std::size_t(h);
  }
};

std::uint32_t float_bits(float value) {
  std::uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

// The creaseAngle rule (VRML97 §6.23): a corner's normal is the area-weighted mean of the normals
// of the faces around its vertex that make an angle below creaseAngle with its own face.
void smooth_normals(const PolygonSet& set, const std::vector<glm::dvec3>& face_normals, const std::vector<bool>& usable,
                    std::vector<glm::vec3>& corner_normals, Context& context) {
  const std::size_t positions = set.positions.size();
  std::vector<std::uint32_t> start(positions + 1, 0), last_face(positions, std::uint32_t(-1));
  for (std::size_t f = 0; f < set.face_count(); ++f) {
    if (!usable[f]) continue;
    for (std::size_t c = set.face_begin(f); c < set.face_ends[f]; ++c) {
      const std::uint32_t p = set.corners[c].position;
      if (last_face[p] == f) continue;
      last_face[p] = std::uint32_t(f);
      ++start[p + 1];
    }
  }
  for (std::size_t p = 0; p < positions; ++p) start[p + 1] += start[p];
  std::vector<std::uint32_t> faces(start[positions]);
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  std::fill(last_face.begin(), last_face.end(), std::uint32_t(-1));
  for (std::size_t f = 0; f < set.face_count(); ++f) {
    if (!usable[f]) continue;
    for (std::size_t c = set.face_begin(f); c < set.face_ends[f]; ++c) {
      const std::uint32_t p = set.corners[c].position;
      if (last_face[p] == f) continue;
      last_face[p] = std::uint32_t(f);
      faces[fill[p]++] = std::uint32_t(f);
    }
  }
  std::vector<glm::dvec3> unit(face_normals.size());
  for (std::size_t f = 0; f < face_normals.size(); ++f) unit[f] = normalized_or(face_normals[f], glm::dvec3(0.0));
  const double cos_crease = set.crease_angle >= kPi ? -2.0 : std::cos(double(set.crease_angle));
  std::uint64_t budget = context.options().max_work;
  bool flattened = false;
  for (std::size_t f = 0; f < set.face_count(); ++f) {
    if (!usable[f]) continue;
    for (std::size_t c = set.face_begin(f); c < set.face_ends[f]; ++c) {
      const std::uint32_t p = set.corners[c].position;
      const std::uint32_t around = start[p + 1] - start[p];
      if (around > budget) {
        flattened = true;
        corner_normals[c] = glm::vec3(unit[f]);
        continue;
      }
      budget -= around;
      glm::dvec3 sum(0.0);
      for (std::uint32_t k = start[p]; k < start[p + 1]; ++k) {
        const std::uint32_t g = faces[k];
        if (g == f || glm::dot(unit[f], unit[g]) > cos_crease) sum += face_normals[g];
      }
      corner_normals[c] = glm::vec3(normalized_or(sum, unit[f]));
    }
  }
  if (flattened) context.warn("creaseAngle smoothing stopped at its work limit; the remaining corners are flat");
}

// What emit_polygons found, for VertexRefresh: each face's state and, when vertices were found by
// position, the point of each vertex.
struct EmitTrace {
  std::vector<std::uint8_t> face_states;
  bool keyed_by_position = false;
  std::vector<std::uint32_t> point_of_vertex;
};

// Turns a PolygonSet into triangles: winding (ccw), normals, triangulation, one vertex per
// distinct (position, normal, color, texcoord) corner, and for 2-D sets the face outlines.
Result<void> emit_polygons(PolygonSet& set, Context& context, EmitTrace* trace = nullptr) {
  Mesh& mesh = context.mesh();
  const std::size_t face_count = set.face_count();
  std::vector<glm::dvec3> face_normals(face_count, glm::dvec3(0.0));
  std::vector<bool> usable(face_count, false);
  std::vector<glm::dvec3> points;
  for (std::size_t f = 0; f < face_count; ++f) {
    const std::size_t begin = set.face_begin(f), end = set.face_ends[f];
    points.clear();
    bool all_finite = true;
    for (std::size_t c = begin; c < end; ++c) {
      const glm::vec3& p = set.positions[set.corners[c].position];
      all_finite = all_finite && finite(p);
      points.emplace_back(p);
    }
    glm::dvec3 normal(0.0);
    const FaceState state = classify_face(points, all_finite, normal);
    if (trace != nullptr) trace->face_states.push_back(std::uint8_t(state));
    const auto label = [&] { return "face " + std::to_string(set.face_labels[f]); };
    switch (state) {
      case FaceState::TooFewCorners: context.warn(label() + " has fewer than 3 vertices; skipped"); continue;
      case FaceState::NotFinite: context.warn(label() + " has a coordinate that is not a finite number; skipped"); continue;
      case FaceState::TooLarge: context.warn(label() + " is too large to orient; skipped"); continue;
      case FaceState::NoArea: continue;  // nothing to draw
      case FaceState::Drawn: break;
    }
    if (!set.ccw) {
      std::reverse(set.corners.begin() + std::ptrdiff_t(begin), set.corners.begin() + std::ptrdiff_t(end));
      normal = -normal;
    }
    if (set.face_up && normal.z < 0) {
      std::reverse(set.corners.begin() + std::ptrdiff_t(begin), set.corners.begin() + std::ptrdiff_t(end));
      normal = -normal;
    }
    face_normals[f] = normal;
    usable[f] = true;
  }

  std::vector<glm::vec3> corner_normals;
  if (set.lit) {
    corner_normals.resize(set.corners.size());
    if (set.given_normals) {
      for (std::size_t c = 0; c < set.corners.size(); ++c) corner_normals[c] = set.normals[std::size_t(set.corners[c].normal)];
    } else if (set.crease_angle > 0.0f) {
      smooth_normals(set, face_normals, usable, corner_normals, context);
    } else {
      for (std::size_t f = 0; f < face_count; ++f)
        for (std::size_t c = set.face_begin(f); c < set.face_ends[f]; ++c)
          corner_normals[c] = glm::vec3(normalized_or(face_normals[f], glm::dvec3(0, 0, 1)));
    }
  }

  // When every attribute of a corner follows its position (per-vertex through coordIndex, the
  // usual case), distinct corners are distinct positions: a table replaces the hash map, and
  // the vertices come out in the same order.
  const bool keyed_by_position = std::all_of(set.corners.begin(), set.corners.end(), [&](const Corner& corner) {
    const auto follows = [&](bool present, std::int32_t index) {
      return present ? index == std::int32_t(corner.position) : index == -1;
    };
    return (!set.lit || (set.given_normals && corner.normal == std::int32_t(corner.position))) &&
           follows(set.has_colors, corner.color) && follows(set.has_texcoords, corner.texcoord);
  });
  constexpr std::uint32_t kNoVertex = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> vertex_of_position(keyed_by_position ? set.positions.size() : 0, kNoVertex);
  std::unordered_map<VertexKey, std::uint32_t, VertexKeyHash> vertices;
  if (!keyed_by_position) vertices.reserve(set.corners.size());
  if (trace != nullptr) trace->keyed_by_position = keyed_by_position;
  std::vector<std::uint32_t> face_vertices, triangles;
  std::vector<glm::dvec3> polygon;
  std::uint64_t ear_budget = context.options().max_work;
  bool ear_fallback = false;
  for (std::size_t f = 0; f < face_count; ++f) {
    if (!usable[f]) continue;
    const std::size_t begin = set.face_begin(f), end = set.face_ends[f];
    face_vertices.clear();
    for (std::size_t c = begin; c < end; ++c) {
      const Corner& corner = set.corners[c];
      std::uint32_t vertex;
      bool inserted;
      if (keyed_by_position) {
        std::uint32_t& slot = vertex_of_position[corner.position];
        inserted = slot == kNoVertex;
        if (inserted) {
          slot = std::uint32_t(mesh.positions.size());
          if (trace != nullptr) trace->point_of_vertex.push_back(corner.position);
        }
        vertex = slot;
      } else {
        VertexKey key{corner.position, {0, 0, 0}, corner.color, corner.texcoord};
        if (set.lit)
          for (int axis = 0; axis < 3; ++axis) key.normal[axis] = float_bits(corner_normals[c][axis]);
        const auto [slot, added] = vertices.try_emplace(key, std::uint32_t(mesh.positions.size()));
        inserted = added;
        vertex = slot->second;
      }
      if (inserted) {
        M4F_TRY(context.check_vertices(mesh.positions.size() + 1, "the faces"));
        mesh.positions.push_back(set.positions[corner.position]);
        if (set.lit) mesh.normals.push_back(corner_normals[c]);
        if (set.has_colors) mesh.colors.push_back(set.colors[std::size_t(corner.color)]);
        if (set.has_texcoords) mesh.texcoords.push_back(set.texcoords[std::size_t(corner.texcoord)]);
      }
      face_vertices.push_back(vertex);
    }
    triangles.clear();
    const std::size_t size = end - begin;
    if (set.convex || size == 3) {
      for (std::uint32_t k = 1; k + 1 < size; ++k) triangles.insert(triangles.end(), {0u, k, k + 1});
    } else {
      polygon.clear();
      for (std::size_t c = begin; c < end; ++c) polygon.emplace_back(set.positions[set.corners[c].position]);
      ear_clip(project(polygon, face_normals[f]), triangles, ear_budget, ear_fallback);
    }
    for (const std::uint32_t local : triangles) mesh.indices.push_back(face_vertices[local]);
    if (set.outline) {
      for (std::size_t k = 0; k < size; ++k) {
        mesh.outline_indices.push_back(face_vertices[k]);
        mesh.outline_indices.push_back(face_vertices[(k + 1) % size]);
      }
    }
  }
  if (ear_fallback) context.warn("a face could not be ear-clipped (self-intersecting, or past the work limit); it was fanned");
  return {};
}

// --- IndexedFaceSet and IndexedFaceSet2D ----------------------------------------------------

// One attribute's binding (VRML97 §6.23): per vertex through its own index (or coordIndex), or
// per face through its index (or face order).
struct Binding {
  std::size_t count = 0;  // values available; 0 = attribute absent
  const std::vector<std::int32_t>* index = nullptr;
  bool per_vertex = true;
  const char* name = "";
};

// The value index of the corner at coordIndex position `at` of face `face`, or nullopt.
std::optional<std::int64_t> bound_index(const Binding& binding, const std::vector<std::int32_t>& coord_index,
                                        std::size_t at, std::size_t face) {
  std::int64_t value;
  if (binding.per_vertex) {
    if (binding.index->empty()) value = coord_index[at];
    else if (at < binding.index->size()) value = (*binding.index)[at];
    else return std::nullopt;
  } else {
    if (binding.index->empty()) value = std::int64_t(face);
    else if (face < binding.index->size()) value = (*binding.index)[face];
    else return std::nullopt;
  }
  if (value < 0 || std::uint64_t(value) >= binding.count) return std::nullopt;
  return value;
}

// Reads coordIndex faces into `set`, skipping (with a warning) each face with a bad index.
Result<void> read_indexed_faces(PolygonSet& set, const std::vector<std::int32_t>& coord_index, const Binding& normal,
                                const Binding& color, const Binding& texcoord, Context& context) {
  std::vector<Corner> face;
  std::size_t face_number = 0;
  for (std::size_t begin = 0; begin < coord_index.size(); ++face_number) {
    std::size_t end = begin;
    while (end < coord_index.size() && coord_index[end] != -1) ++end;
    face.clear();
    std::string problem;
    for (std::size_t at = begin; at < end && problem.empty(); ++at) {
      Corner corner;
      const std::int32_t position = coord_index[at];
      if (position < 0 || std::size_t(position) >= set.positions.size()) {
        problem = "coordIndex " + std::to_string(position) + " is out of range (" + std::to_string(set.positions.size()) + " points)";
        break;
      }
      corner.position = std::uint32_t(position);
      for (const auto& [binding, slot] : {std::pair{&normal, &corner.normal}, std::pair{&color, &corner.color}, std::pair{&texcoord, &corner.texcoord}}) {
        if (binding->count == 0) continue;
        const auto value = bound_index(*binding, coord_index, at, face_number);
        if (!value) {
          problem = std::string(binding->name) + " has no valid entry for this face (" + std::to_string(binding->count) + " values)";
          break;
        }
        *slot = std::int32_t(*value);
      }
      face.push_back(corner);
    }
    if (!problem.empty()) context.warn("face " + std::to_string(face_number) + ": " + problem + "; skipped");
    else if (!face.empty()) {
      set.corners.insert(set.corners.end(), face.begin(), face.end());
      set.end_face(face_number);
    }
    begin = end + 1;
  }
  return {};
}

// VRML97 §6.23 default texture mapping: S along the bounding box's largest dimension, T along the
// next (ties in X, Y, Z order), both scaled by the largest size.
// `corner_points`: the position of each corner of the faces read.
std::vector<glm::vec2> default_texcoords_3d(const std::vector<glm::vec3>& positions, const std::vector<std::uint32_t>& corner_points) {
  glm::vec3 low(std::numeric_limits<float>::max()), high(std::numeric_limits<float>::lowest());
  for (const std::uint32_t point : corner_points) {
    const glm::vec3& p = positions[point];
    if (!finite(p)) continue;
    low = glm::min(low, p);
    high = glm::max(high, p);
  }
  const glm::vec3 size = glm::max(high - low, glm::vec3(0.0f));
  int order[3] = {0, 1, 2};
  std::stable_sort(order, order + 3, [&](int a, int b) { return size[a] > size[b]; });
  const int s_axis = order[0], t_axis = order[1];
  const float scale = size[s_axis] > 0.0f && std::isfinite(size[s_axis]) ? 1.0f / size[s_axis] : 0.0f;
  std::vector<glm::vec2> texcoords(positions.size(), glm::vec2(0.0f));
  for (const std::uint32_t point : corner_points) {
    const glm::vec3& p = positions[point];
    texcoords[point] = {(p[s_axis] - low[s_axis]) * scale, (p[t_axis] - low[t_axis]) * scale};
  }
  return texcoords;
}

// 2-D default mapping: the bounding box onto the unit square (decision C5).
std::vector<glm::vec2> bbox_texcoords_2d(const std::vector<glm::vec3>& positions) {
  glm::vec2 low(std::numeric_limits<float>::max()), high(std::numeric_limits<float>::lowest());
  for (const glm::vec3& p : positions) {
    if (!finite(p)) continue;
    low = glm::min(low, glm::vec2(p));
    high = glm::max(high, glm::vec2(p));
  }
  const glm::vec2 size = high - low;
  std::vector<glm::vec2> texcoords;
  texcoords.reserve(positions.size());
  for (const glm::vec3& p : positions) {
    glm::vec2 st(0.0f);
    for (int axis = 0; axis < 2; ++axis)
      if (size[axis] > 0.0f && std::isfinite(size[axis])) st[axis] = (p[axis] - low[axis]) / size[axis];
    texcoords.push_back(st);
  }
  return texcoords;
}

Result<void> build_indexed_face_set(const Node& node, bool two_d, Context& context) {
  GeometryResult& result = context.result();
  PolygonSet set;
  const Node* coord = child(node, "coord", result);
  set.positions = two_d ? coordinates_2d(coord) : coordinates_3d(coord);
  const Node* color_node = child(node, "color", result);
  const Node* normal_node = two_d ? nullptr : child(node, "normal", result);
  const Node* texcoord_node = child(node, "texCoord", result);
  set.colors = colors_of(color_node);
  for (const bifs::Vec3f& n : list<bifs::Vec3f>(normal_node, "vector")) set.normals.push_back(given_normal(n));
  for (const bifs::Vec2f& t : list<bifs::Vec2f>(texcoord_node, "point")) set.texcoords.emplace_back(t.x, t.y);
  if (texcoord_node != nullptr && set.texcoords.empty()) context.warn("its TextureCoordinate is empty; the default mapping is used");

  const std::vector<std::int32_t> coord_index = coord_index_of(node, two_d, set.positions.size());
  const Binding normal{set.normals.size(), &list<std::int32_t>(&node, "normalIndex"), value_or(node, "normalPerVertex", true), "normalIndex"};
  const Binding color{set.colors.size(), &list<std::int32_t>(&node, "colorIndex"), value_or(node, "colorPerVertex", true), "colorIndex"};
  const Binding texcoord{set.texcoords.size(), &list<std::int32_t>(&node, "texCoordIndex"), true, "texCoordIndex"};
  if (color_node != nullptr && set.colors.empty()) context.warn("its Color is empty; the material's colour is used");
  if (normal_node != nullptr && set.normals.empty()) context.warn("its Normal is empty; normals are generated");
  M4F_TRY(read_indexed_faces(set, coord_index, normal, color, texcoord, context));

  set.lit = !two_d;
  set.given_normals = !set.normals.empty();
  set.has_colors = !set.colors.empty();
  set.convex = value_or(node, "convex", true);
  set.ccw = two_d ? true : value_or(node, "ccw", true);
  set.face_up = two_d;
  set.outline = two_d;
  set.crease_angle = value_or(node, "creaseAngle", 0.0f);
  if (!std::isfinite(set.crease_angle)) set.crease_angle = 0.0f;
  set.has_texcoords = true;
  std::vector<std::uint32_t> corner_points(set.corners.size());
  for (std::size_t c = 0; c < set.corners.size(); ++c) corner_points[c] = set.corners[c].position;
  const bool default_texcoords = set.texcoords.empty();
  if (default_texcoords) {
    set.texcoords = two_d ? bbox_texcoords_2d(set.positions) : default_texcoords_3d(set.positions, corner_points);
    for (Corner& corner : set.corners) corner.texcoord = std::int32_t(corner.position);
  }
  context.mesh().solid = two_d ? false : value_or(node, "solid", true);
  bool triangles_only = true;
  for (std::size_t f = 0; f < set.face_count(); ++f) triangles_only = triangles_only && set.face_ends[f] - set.face_begin(f) <= 3;
  const bool may_refresh = !two_d && set.given_normals && (set.convex || triangles_only);
  EmitTrace trace;
  M4F_TRY(emit_polygons(set, context, may_refresh ? &trace : nullptr));
  if (may_refresh && trace.keyed_by_position) {
    VertexRefresh& refresh = result.refresh.emplace();
    refresh.coord = coord;
    refresh.normal = normal_node;
    refresh.point_count = set.positions.size();
    refresh.normal_count = set.normals.size();
    refresh.point_of_vertex = std::move(trace.point_of_vertex);
    refresh.corner_points = std::move(corner_points);
    refresh.face_ends = std::move(set.face_ends);
    refresh.face_states = std::move(trace.face_states);
    refresh.default_texcoords = default_texcoords;
  }
  return {};
}

// --- Lines and points -----------------------------------------------------------------------

Result<void> build_indexed_line_set(const Node& node, bool two_d, Context& context) {
  GeometryResult& result = context.result();
  Mesh& mesh = context.mesh();
  mesh.primitive = Primitive::Lines;
  mesh.solid = false;
  const Node* coord = child(node, "coord", result);
  const std::vector<glm::vec3> points = two_d ? coordinates_2d(coord) : coordinates_3d(coord);
  const Node* color_node = child(node, "color", result);
  const std::vector<glm::vec4> colors = colors_of(color_node);
  if (color_node != nullptr && colors.empty()) context.warn("its Color is empty; the material's colour is used");
  const std::vector<std::int32_t> coord_index = coord_index_of(node, two_d, points.size());
  const Binding color{colors.size(), &list<std::int32_t>(&node, "colorIndex"), value_or(node, "colorPerVertex", true), "colorIndex"};

  std::unordered_map<std::uint64_t, std::uint32_t> vertices;
  std::vector<std::uint32_t> polyline;
  std::size_t number = 0;
  for (std::size_t begin = 0; begin < coord_index.size(); ++number) {
    std::size_t end = begin;
    while (end < coord_index.size() && coord_index[end] != -1) ++end;
    std::vector<std::pair<std::uint32_t, std::int64_t>> corners;
    std::string problem;
    for (std::size_t at = begin; at < end; ++at) {
      const std::int32_t position = coord_index[at];
      if (position < 0 || std::size_t(position) >= points.size()) {
        problem = "coordIndex " + std::to_string(position) + " is out of range (" + std::to_string(points.size()) + " points)";
        break;
      }
      if (!finite(points[std::size_t(position)])) {
        problem = "a coordinate is not a finite number";
        break;
      }
      std::int64_t color_value = -1;
      if (color.count > 0) {
        const auto value = bound_index(color, coord_index, at, number);
        if (!value) {
          problem = "colorIndex has no valid entry for it (" + std::to_string(colors.size()) + " colors)";
          break;
        }
        color_value = *value;
      }
      corners.emplace_back(std::uint32_t(position), color_value);
    }
    begin = end + 1;
    if (!problem.empty()) {
      context.warn("polyline " + std::to_string(number) + ": " + problem + "; skipped");
      continue;
    }
    polyline.clear();
    for (const auto& [position, color_value] : corners) {
      const std::uint64_t key = (std::uint64_t(position) << 32) | std::uint32_t(color_value);
      const auto [slot, inserted] = vertices.try_emplace(key, std::uint32_t(mesh.positions.size()));
      if (inserted) {
        M4F_TRY(context.check_vertices(mesh.positions.size() + 1, "the polylines"));
        mesh.positions.push_back(points[position]);
        if (color.count > 0) mesh.colors.push_back(colors[std::size_t(color_value)]);
      }
      polyline.push_back(slot->second);
    }
    for (std::size_t k = 1; k < polyline.size(); ++k) mesh.indices.insert(mesh.indices.end(), {polyline[k - 1], polyline[k]});
  }
  return {};
}

Result<void> build_point_set(const Node& node, bool two_d, Context& context) {
  GeometryResult& result = context.result();
  Mesh& mesh = context.mesh();
  mesh.primitive = Primitive::Points;
  mesh.solid = false;
  const Node* coord = child(node, "coord", result);
  const std::vector<glm::vec3> points = two_d ? coordinates_2d(coord) : coordinates_3d(coord);
  const Node* color_node = child(node, "color", result);
  const std::vector<glm::vec4> colors = colors_of(color_node);
  M4F_TRY(context.check_vertices(points.size(), "the points"));
  const bool colored = color_node != nullptr && colors.size() >= points.size() && !points.empty();
  if (color_node != nullptr && !colored && !points.empty())
    context.warn("its Color has " + std::to_string(colors.size()) + " colors for " + std::to_string(points.size()) + " points; the material's colour is used");
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!finite(points[i])) {
      context.warn("point " + std::to_string(i) + " is not a finite number; skipped");
      continue;
    }
    mesh.indices.push_back(std::uint32_t(mesh.positions.size()));
    mesh.positions.push_back(points[i]);
    if (colored) mesh.colors.push_back(colors[i]);
  }
  return {};
}

// --- Primitives (VRML97 §6.4, §6.9, §6.12, §6.44) -------------------------------------------

struct MeshWriter {
  Mesh& mesh;
  std::uint32_t add(const glm::vec3& position, const glm::vec3& normal, const glm::vec2& texcoord) {
    mesh.positions.push_back(position);
    mesh.normals.push_back(normal);
    mesh.texcoords.push_back(texcoord);
    return std::uint32_t(mesh.positions.size() - 1);
  }
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) { mesh.indices.insert(mesh.indices.end(), {a, b, c}); }
  void quad(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    triangle(a, b, c);
    triangle(a, c, d);
  }
};

// The direction at texture s around the y axis: s = 0 at the back (-Z), increasing
// counter-clockwise seen from above (§6.12, §6.44): -X at 0.25, +Z at 0.5, +X at 0.75.
glm::vec3 around_y(double s) {
  const double angle = 2.0 * kPi * s;
  return {float(-std::sin(angle)), 0.0f, float(-std::cos(angle))};
}

std::uint32_t segments_of(std::uint32_t requested, std::uint32_t minimum) { return std::clamp<std::uint32_t>(requested, minimum, 1u << 16); }

Result<void> build_box(const Node& node, Context& context) {
  const bifs::Vec3f size = value_or(node, "size", bifs::Vec3f{2, 2, 2});
  const glm::vec3 half = to_vec3(size) * 0.5f;
  if (!finite(half)) {
    context.warn("its size is not a finite number; nothing is drawn");
    return {};
  }
  // Each face: outward normal, then the right and up directions of its texture seen from
  // outside (§6.4: the sides upright with +Y up; the top with -Z up; the bottom with +Z up).
  struct Face {
    glm::vec3 normal, right, up;
  };
  static const Face kFaces[6] = {
      {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}}, {{1, 0, 0}, {0, 0, -1}, {0, 1, 0}},
      {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}}, {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}},  {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
  };
  MeshWriter writer{context.mesh()};
  for (const Face& face : kFaces) {
    const glm::vec3 centre = face.normal * half, right = face.right * half, up = face.up * half;
    const std::uint32_t a = writer.add(centre - right - up, face.normal, {0, 0});
    const std::uint32_t b = writer.add(centre + right - up, face.normal, {1, 0});
    const std::uint32_t c = writer.add(centre + right + up, face.normal, {1, 1});
    const std::uint32_t d = writer.add(centre - right + up, face.normal, {0, 1});
    writer.quad(a, b, c, d);
  }
  return {};
}

Result<void> build_sphere(const Node& node, Context& context) {
  const float radius = value_or(node, "radius", 1.0f);
  if (!finite(radius)) {
    context.warn("its radius is not a finite number; nothing is drawn");
    return {};
  }
  const std::uint32_t slices = segments_of(context.options().sphere_slices, 3);
  const std::uint32_t stacks = segments_of(context.options().sphere_stacks, 2);
  M4F_TRY(context.check_vertices(std::uint64_t(slices + 1) * (stacks + 1), "the sphere"));
  MeshWriter writer{context.mesh()};
  for (std::uint32_t row = 0; row <= stacks; ++row) {
    const double t = double(row) / stacks, polar = kPi * t;  // from the bottom pole
    for (std::uint32_t column = 0; column <= slices; ++column) {
      const double s = double(column) / slices;
      const glm::vec3 ring = around_y(s) * float(std::sin(polar));
      const glm::vec3 normal(ring.x, float(-std::cos(polar)), ring.z);
      writer.add(normal * radius, normal, {float(s), float(t)});
    }
  }
  for (std::uint32_t row = 0; row < stacks; ++row) {
    for (std::uint32_t column = 0; column < slices; ++column) {
      const std::uint32_t a = row * (slices + 1) + column, b = a + 1, d = a + slices + 1, c = d + 1;
      if (row != 0) writer.triangle(a, b, c);
      if (row + 1 != stacks) writer.triangle(a, c, d);
    }
  }
  return {};
}

// A flat disc of `segments` around the y axis at height y, facing +Y (up) or -Y; texcoords cut
// from the unit square as §6.12 says (upright when the top is tilted towards +Z, the bottom
// towards -Z).
void add_disc(MeshWriter& writer, std::uint32_t segments, float radius, float y, bool up) {
  const glm::vec3 normal(0.0f, up ? 1.0f : -1.0f, 0.0f);
  auto texcoord = [&](const glm::vec3& direction) {
    return glm::vec2(0.5f + direction.x * 0.5f, up ? 0.5f - direction.z * 0.5f : 0.5f + direction.z * 0.5f);
  };
  const std::uint32_t centre = writer.add({0.0f, y, 0.0f}, normal, {0.5f, 0.5f});
  for (std::uint32_t k = 0; k < segments; ++k) {
    const glm::vec3 direction = around_y(double(k) / segments);
    writer.add(direction * radius + glm::vec3(0.0f, y, 0.0f), normal, texcoord(direction));
  }
  for (std::uint32_t k = 0; k < segments; ++k) {
    const std::uint32_t here = centre + 1 + k, there = centre + 1 + (k + 1) % segments;
    if (up) writer.triangle(centre, here, there);
    else writer.triangle(centre, there, here);
  }
}

Result<void> build_cylinder(const Node& node, Context& context) {
  const float radius = value_or(node, "radius", 1.0f), height = value_or(node, "height", 2.0f);
  if (!finite(radius) || !finite(height)) {
    context.warn("its radius or height is not a finite number; nothing is drawn");
    return {};
  }
  const std::uint32_t segments = segments_of(context.options().circle_segments, 3);
  M4F_TRY(context.check_vertices(std::uint64_t(segments + 1) * 4 + 2, "the cylinder"));
  MeshWriter writer{context.mesh()};
  const float half = height * 0.5f;
  if (value_or(node, "side", true)) {
    for (std::uint32_t k = 0; k <= segments; ++k) {
      const double s = double(k) / segments;
      const glm::vec3 direction = around_y(s);
      writer.add(direction * radius - glm::vec3(0, half, 0), direction, {float(s), 0.0f});
      writer.add(direction * radius + glm::vec3(0, half, 0), direction, {float(s), 1.0f});
    }
    for (std::uint32_t k = 0; k < segments; ++k) {
      const std::uint32_t bottom = 2 * k;
      writer.quad(bottom, bottom + 2, bottom + 3, bottom + 1);
    }
  }
  if (value_or(node, "top", true)) add_disc(writer, segments, radius, half, true);
  if (value_or(node, "bottom", true)) add_disc(writer, segments, radius, -half, false);
  return {};
}

Result<void> build_cone(const Node& node, Context& context) {
  const float radius = value_or(node, "bottomRadius", 1.0f), height = value_or(node, "height", 2.0f);
  if (!finite(radius) || !finite(height)) {
    context.warn("its bottomRadius or height is not a finite number; nothing is drawn");
    return {};
  }
  const std::uint32_t segments = segments_of(context.options().circle_segments, 3);
  M4F_TRY(context.check_vertices(std::uint64_t(segments) * 3 + 2 + segments, "the cone"));
  MeshWriter writer{context.mesh()};
  const float half = height * 0.5f;
  if (value_or(node, "side", true)) {
    // The slant's outward normal: (height·radial, radius) normalised.
    auto slant = [&](const glm::vec3& direction) {
      return glm::vec3(normalized_or(glm::dvec3(direction * height + glm::vec3(0, radius, 0)), glm::dvec3(0, 1, 0)));
    };
    const std::uint32_t first = std::uint32_t(context.mesh().positions.size());
    for (std::uint32_t k = 0; k <= segments; ++k) {
      const double s = double(k) / segments;
      const glm::vec3 direction = around_y(s);
      writer.add(direction * radius - glm::vec3(0, half, 0), slant(direction), {float(s), 0.0f});
    }
    for (std::uint32_t k = 0; k < segments; ++k) {
      const double s = (k + 0.5) / segments;
      writer.add({0.0f, half, 0.0f}, slant(around_y(s)), {float(s), 1.0f});
    }
    for (std::uint32_t k = 0; k < segments; ++k) writer.triangle(first + k, first + k + 1, first + segments + 1 + k);
  }
  if (value_or(node, "bottom", true)) add_disc(writer, segments, radius, -half, false);
  return {};
}

// --- ElevationGrid (VRML97 §6.16) -----------------------------------------------------------

Result<void> build_elevation_grid(const Node& node, Context& context) {
  GeometryResult& result = context.result();
  const std::int32_t x_dimension = value_or(node, "xDimension", std::int32_t{0});
  const std::int32_t z_dimension = value_or(node, "zDimension", std::int32_t{0});
  const float x_spacing = value_or(node, "xSpacing", 1.0f), z_spacing = value_or(node, "zSpacing", 1.0f);
  const auto& height = list<float>(&node, "height");
  const Node* color_node = child(node, "color", result);
  const Node* normal_node = child(node, "normal", result);
  const Node* texcoord_node = child(node, "texCoord", result);
  if (x_dimension < 2 || z_dimension < 2) return {};
  const std::uint64_t columns = std::uint64_t(x_dimension), rows = std::uint64_t(z_dimension);
  const std::uint64_t points = columns * rows, quads = (columns - 1) * (rows - 1);
  M4F_TRY(context.check_vertices(points, "the grid"));
  M4F_TRY(context.check_vertices(quads * 4, "the grid's quads"));
  if (height.size() < points) {
    context.warn("height has " + std::to_string(height.size()) + " values for " + std::to_string(points) + " grid points; nothing is drawn");
    return {};
  }
  PolygonSet set;
  set.positions.reserve(points);
  for (std::uint64_t j = 0; j < rows; ++j)
    for (std::uint64_t i = 0; i < columns; ++i)
      set.positions.emplace_back(float(i) * x_spacing, height[j * columns + i], float(j) * z_spacing);

  auto per = [&](bool per_vertex) { return per_vertex ? points : quads; };
  set.colors = colors_of(color_node);
  const bool color_per_vertex = value_or(node, "colorPerVertex", true);
  if (color_node != nullptr && set.colors.size() < per(color_per_vertex)) {
    context.warn("its Color has " + std::to_string(set.colors.size()) + " colors for " + std::to_string(per(color_per_vertex)) + "; the material's colour is used");
    set.colors.clear();
  }
  for (const bifs::Vec3f& n : list<bifs::Vec3f>(normal_node, "vector"))
    set.normals.push_back(glm::vec3(normalized_or(glm::dvec3(to_vec3(n)), glm::dvec3(0, 1, 0))));
  const bool normal_per_vertex = value_or(node, "normalPerVertex", true);
  if (normal_node != nullptr && set.normals.size() < per(normal_per_vertex)) {
    context.warn("its Normal has " + std::to_string(set.normals.size()) + " vectors for " + std::to_string(per(normal_per_vertex)) + "; normals are generated");
    set.normals.clear();
  }
  for (const bifs::Vec2f& t : list<bifs::Vec2f>(texcoord_node, "point")) set.texcoords.emplace_back(t.x, t.y);
  if (texcoord_node != nullptr && set.texcoords.size() < points) {
    context.warn("its TextureCoordinate has " + std::to_string(set.texcoords.size()) + " points for " + std::to_string(points) + "; the default mapping is used");
    set.texcoords.clear();
  }
  if (set.texcoords.empty()) {
    for (std::uint64_t j = 0; j < rows; ++j)
      for (std::uint64_t i = 0; i < columns; ++i) set.texcoords.emplace_back(float(i) / float(columns - 1), float(j) / float(rows - 1));
  }
  set.given_normals = !set.normals.empty();
  set.has_colors = !set.colors.empty();
  set.has_texcoords = true;
  set.ccw = value_or(node, "ccw", true);
  set.crease_angle = value_or(node, "creaseAngle", 0.0f);
  if (!std::isfinite(set.crease_angle)) set.crease_angle = 0.0f;
  set.corners.reserve(quads * 4);
  // Counter-clockwise seen from +Y: (i, j), (i, j+1), (i+1, j+1), (i+1, j).
  for (std::uint64_t j = 0; j + 1 < rows; ++j) {
    for (std::uint64_t i = 0; i + 1 < columns; ++i) {
      const std::uint64_t quad = j * (columns - 1) + i;
      for (const auto& [di, dj] : {std::pair{0u, 0u}, std::pair{0u, 1u}, std::pair{1u, 1u}, std::pair{1u, 0u}}) {
        const std::uint64_t vertex = (j + dj) * columns + i + di;
        Corner corner{std::uint32_t(vertex)};
        if (set.given_normals) corner.normal = std::int32_t(normal_per_vertex ? vertex : quad);
        if (set.has_colors) corner.color = std::int32_t(color_per_vertex ? vertex : quad);
        corner.texcoord = std::int32_t(vertex);
        set.corners.push_back(corner);
      }
      set.end_face();
    }
  }
  context.mesh().solid = value_or(node, "solid", true);
  return emit_polygons(set, context);
}

// --- Extrusion (VRML97 §6.18) ---------------------------------------------------------------

struct Frame {  // a spine-aligned cross-section plane
  glm::dvec3 x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};
};

// Rotates v about the unit axis by angle (Rodrigues).
glm::dvec3 rotate(const glm::dvec3& v, const glm::dvec3& axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return v * c + glm::cross(axis, v) * s + axis * glm::dot(axis, v) * (1.0 - c);
}

// The SCP of every spine point (§6.18.1): coincident points share one; a collinear spine turns
// the Y=0 plane from +Y onto the spine's direction; a closed spine (first = last point) uses the
// neighbours across the seam at both ends; an undefined Z takes the first defined one (at the
// start) or the previous one, and each Z is flipped when it turns more than 90° from the last.
std::vector<Frame> spine_frames(const std::vector<glm::dvec3>& spine) {
  const std::size_t count = spine.size();
  std::vector<std::size_t> distinct_of(count);
  std::vector<glm::dvec3> points;
  for (std::size_t i = 0; i < count; ++i) {
    if (points.empty() || spine[i] != points.back()) points.push_back(spine[i]);
    distinct_of[i] = points.size() - 1;
  }
  const std::size_t n = points.size();
  std::vector<Frame> frames(count);
  if (n < 2) return frames;
  const bool closed = n > 2 && points.front() == points.back();
  auto is_zero = [](const glm::dvec3& v, double scale) { return !(glm::length(v) > 1e-12 * scale); };

  std::vector<glm::dvec3> z(n, glm::dvec3(0.0));
  bool any_defined = false;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const glm::dvec3 forward = points[i + 1] - points[i], backward = points[i - 1] - points[i];
    z[i] = glm::cross(forward, backward);
    if (is_zero(z[i], glm::length(forward) * glm::length(backward))) z[i] = glm::dvec3(0.0);
    else any_defined = true;
  }
  if (closed) {
    const glm::dvec3 forward = points[1] - points[0], backward = points[n - 2] - points[0];
    z[0] = glm::cross(forward, backward);
    if (is_zero(z[0], glm::length(forward) * glm::length(backward))) z[0] = glm::dvec3(0.0);
    else any_defined = true;
  }
  std::vector<Frame> distinct(n);
  if (!any_defined) {
    // Collinear: the rotation of +Y onto the spine's direction applied to the Y=0 plane.
    const glm::dvec3 direction = glm::normalize(points[1] - points[0]);
    const glm::dvec3 axis = glm::cross(glm::dvec3(0, 1, 0), direction);
    const double angle = std::atan2(glm::length(axis), direction.y);
    Frame frame;
    if (glm::length(axis) > 1e-12) {
      const glm::dvec3 unit = glm::normalize(axis);
      frame = {rotate({1, 0, 0}, unit, angle), direction, rotate({0, 0, 1}, unit, angle)};
    } else if (direction.y < 0) {
      frame = {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
    }
    std::fill(distinct.begin(), distinct.end(), frame);
  } else {
    if (!closed) {
      z[0] = z[1];
      z[n - 1] = z[n - 2];
    }
    // Undefined Zs: the first defined one before it, else the previous one.
    std::size_t first_defined = 0;
    while (z[first_defined] == glm::dvec3(0.0)) ++first_defined;
    for (std::size_t i = 0; i < first_defined; ++i) z[i] = z[first_defined];
    for (std::size_t i = 1; i < n; ++i)
      if (z[i] == glm::dvec3(0.0)) z[i] = z[i - 1];
    for (std::size_t i = 1; i < n; ++i)
      if (glm::dot(z[i], z[i - 1]) < 0) z[i] = -z[i];
    if (closed) z[n - 1] = z[0];
    for (std::size_t i = 0; i < n; ++i) {
      glm::dvec3 y;
      if (closed && (i == 0 || i == n - 1)) y = points[1] - points[n - 2];
      else if (i == 0) y = points[1] - points[0];
      else if (i == n - 1) y = points[n - 1] - points[n - 2];
      else y = points[i + 1] - points[i - 1];
      if (glm::length(y) == 0.0) y = points[std::min(i + 1, n - 1)] - points[i == 0 ? 0 : i - 1];
      Frame& frame = distinct[i];
      frame.y = normalized_or(y, {0, 1, 0});
      frame.z = normalized_or(z[i], {0, 0, 1});
      frame.x = normalized_or(glm::cross(frame.y, frame.z), {1, 0, 0});
    }
  }
  for (std::size_t i = 0; i < count; ++i) frames[i] = distinct[distinct_of[i]];
  return frames;
}

Result<void> build_extrusion(const Node& node, Context& context) {
  const auto& cross_section = list<bifs::Vec2f>(&node, "crossSection");
  const auto& spine_field = list<bifs::Vec3f>(&node, "spine");
  const auto& scales = list<bifs::Vec2f>(&node, "scale");
  const auto& orientations = list<bifs::Rotation>(&node, "orientation");
  const std::size_t rings = spine_field.size(), m = cross_section.size();
  context.mesh().solid = value_or(node, "solid", true);
  if (rings < 2 || m < 2) return {};
  M4F_TRY(context.check_vertices(std::uint64_t(rings) * m, "the extrusion"));
  M4F_TRY(context.check_vertices(std::uint64_t(rings - 1) * (m - 1) * 4 + 2 * m, "the extrusion's faces"));
  for (const bifs::Vec3f& p : spine_field)
    if (!finite(to_vec3(p))) {
      context.warn("a spine point is not a finite number; nothing is drawn");
      return {};
    }
  for (const bifs::Vec2f& p : cross_section)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      context.warn("a crossSection point is not a finite number; nothing is drawn");
      return {};
    }
  std::vector<glm::dvec3> spine;
  for (const bifs::Vec3f& p : spine_field) spine.emplace_back(to_vec3(p));
  const std::vector<Frame> frames = spine_frames(spine);
  const bool spine_closed = rings > 2 && spine.front() == spine.back();
  const bool section_closed = cross_section.front() == cross_section.back();

  // One scale and orientation apply to every spine point; past the last given, the last.
  auto scale_at = [&](std::size_t i) {
    if (scales.empty()) return glm::dvec2(1.0);
    const bifs::Vec2f& s = scales[std::min(i, scales.size() - 1)];
    return glm::dvec2(s.x, s.y);
  };
  auto orientation_at = [&](std::size_t i) {
    return orientations.empty() ? bifs::Rotation{} : orientations[std::min(i, orientations.size() - 1)];
  };
  PolygonSet set;
  // ring_start[i]: the position index of cross-section point 0 at spine point i.
  std::vector<std::uint32_t> ring_start(rings);
  const std::size_t ring_size = section_closed ? m - 1 : m;
  for (std::size_t i = 0; i < rings; ++i) {
    // The last ring of a closed spine with the first one's scale and orientation is the first.
    const bool shares_first = spine_closed && i + 1 == rings && scale_at(i) == scale_at(0) && orientation_at(i) == orientation_at(0);
    if (shares_first) {
      ring_start[i] = ring_start[0];
      continue;
    }
    const Frame& frame = frames[spine_closed && i + 1 == rings ? 0 : i];
    const glm::dvec2 scale = scale_at(i);
    const bifs::Rotation rotation = orientation_at(i);
    const glm::dvec3 axis(rotation.x, rotation.y, rotation.z);
    const bool rotates = glm::length(axis) > 0.0 && std::isfinite(rotation.angle) && finite(axis);
    ring_start[i] = std::uint32_t(set.positions.size());
    for (std::size_t j = 0; j < ring_size; ++j) {
      glm::dvec3 offset = frame.x * (cross_section[j].x * scale.x) + frame.z * (cross_section[j].y * scale.y);
      if (rotates) offset = rotate(offset, glm::normalize(axis), rotation.angle);
      set.positions.emplace_back(spine[i] + offset);
    }
  }
  auto position = [&](std::size_t i, std::size_t j) { return ring_start[i] + std::uint32_t(j % ring_size); };

  // Side texcoords (§6.18.1): s along the crossSection and t along the spine, each by length.
  auto cumulative = [](std::size_t count, auto&& step) {
    std::vector<double> at(count, 0.0);
    for (std::size_t k = 1; k < count; ++k) at[k] = at[k - 1] + step(k);
    const double total = at.back();
    for (std::size_t k = 0; k < count; ++k) at[k] = total > 0 && std::isfinite(total) ? at[k] / total : double(k) / double(count - 1);
    return at;
  };
  const auto s_at = cumulative(m, [&](std::size_t k) {
    return glm::length(glm::dvec2(cross_section[k].x, cross_section[k].y) - glm::dvec2(cross_section[k - 1].x, cross_section[k - 1].y));
  });
  const auto t_at = cumulative(rings, [&](std::size_t k) { return glm::length(spine[k] - spine[k - 1]); });
  for (std::size_t i = 0; i < rings; ++i)
    for (std::size_t j = 0; j < m; ++j) set.texcoords.emplace_back(float(s_at[j]), float(t_at[i]));

  for (std::size_t i = 0; i + 1 < rings; ++i) {
    for (std::size_t j = 0; j + 1 < m; ++j) {
      for (const auto& [di, dj] : {std::pair{0u, 0u}, std::pair{0u, 1u}, std::pair{1u, 1u}, std::pair{1u, 0u}})
        set.corners.push_back({position(i + di, j + dj), -1, -1, std::int32_t((i + di) * m + j + dj)});
      set.end_face();
    }
  }
  // Caps: the crossSection as a polygon, its bounding box's larger side onto 0..1 (S along X, T
  // along Z). The end cap keeps the crossSection's order, which faces along the spine when the
  // sides face out; the begin cap is reversed.
  const bool begin_cap = value_or(node, "beginCap", true), end_cap = value_or(node, "endCap", true);
  if ((begin_cap || end_cap) && ring_size >= 3) {
    glm::dvec2 low(cross_section[0].x, cross_section[0].y), high = low;
    for (const bifs::Vec2f& p : cross_section) {
      low = glm::min(low, glm::dvec2(p.x, p.y));
      high = glm::max(high, glm::dvec2(p.x, p.y));
    }
    const double side = std::max(high.x - low.x, high.y - low.y);
    const std::int32_t cap_texcoords = std::int32_t(set.texcoords.size());
    for (std::size_t j = 0; j < ring_size; ++j)
      set.texcoords.emplace_back(side > 0 ? float((cross_section[j].x - low.x) / side) : 0.0f,
                                 side > 0 ? float((cross_section[j].y - low.y) / side) : 0.0f);
    if (begin_cap) {
      for (std::size_t j = ring_size; j-- > 0;) set.corners.push_back({position(0, j), -1, -1, cap_texcoords + std::int32_t(j)});
      set.end_face();
    }
    if (end_cap) {
      for (std::size_t j = 0; j < ring_size; ++j) set.corners.push_back({position(rings - 1, j), -1, -1, cap_texcoords + std::int32_t(j)});
      set.end_face();
    }
  }
  set.has_texcoords = true;
  set.convex = value_or(node, "convex", true);
  set.ccw = value_or(node, "ccw", true);
  set.crease_angle = value_or(node, "creaseAngle", 0.0f);
  if (!std::isfinite(set.crease_angle)) set.crease_angle = 0.0f;
  return emit_polygons(set, context);
}

// --- 2-D shapes (14496-1 §9.4.2) -------------------------------------------------------------

Result<void> build_rectangle(const Node& node, Context& context) {
  const bifs::Vec2f size = value_or(node, "size", bifs::Vec2f{2, 2});
  Mesh& mesh = context.mesh();
  mesh.solid = false;
  if (!std::isfinite(size.x) || !std::isfinite(size.y)) {
    context.warn("its size is not a finite number; nothing is drawn");
    return {};
  }
  const float x = size.x * 0.5f, y = size.y * 0.5f;
  mesh.positions = {{-x, -y, 0}, {x, -y, 0}, {x, y, 0}, {-x, y, 0}};
  mesh.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  mesh.indices = {0, 1, 2, 0, 2, 3};
  mesh.outline_indices = {0, 1, 1, 2, 2, 3, 3, 0};
  return {};
}

Result<void> build_circle(const Node& node, Context& context) {
  const float radius = value_or(node, "radius", 1.0f);
  Mesh& mesh = context.mesh();
  mesh.solid = false;
  if (!std::isfinite(radius)) {
    context.warn("its radius is not a finite number; nothing is drawn");
    return {};
  }
  const std::uint32_t segments = segments_of(context.options().circle_segments, 3);
  M4F_TRY(context.check_vertices(std::uint64_t(segments) + 1, "the circle"));
  mesh.positions.emplace_back(0.0f);
  mesh.texcoords.emplace_back(0.5f, 0.5f);
  for (std::uint32_t k = 0; k < segments; ++k) {
    const double angle = 2.0 * kPi * k / segments;
    const glm::vec2 direction(float(std::cos(angle)), float(std::sin(angle)));
    mesh.positions.emplace_back(direction * radius, 0.0f);
    mesh.texcoords.push_back(0.5f + direction * 0.5f);
  }
  for (std::uint32_t k = 0; k < segments; ++k) {
    const std::uint32_t here = 1 + k, there = 1 + (k + 1) % segments;
    mesh.indices.insert(mesh.indices.end(), {0u, here, there});
    mesh.outline_indices.insert(mesh.outline_indices.end(), {here, there});
  }
  return {};
}

// Curve2D (14496-1 §9.4.2.21, GPAC's reading): the first point starts the curve; each `type`
// entry then takes points: 0 moveTo (1, starts a new sub-path), 1 lineTo (1), 2 curveTo (3: two
// control points and the end of a cubic Bézier), 3 nextCurveTo (2: its first control point is
// the previous one mirrored about the current point). Points left after the types (all of them
// when `type` is empty) are the control points of one Bézier curve of that degree.
class CurveFlattener {
 public:
  CurveFlattener(std::uint32_t segments_per_piece, Context& context) : segments_(segments_per_piece), context_(context) {}

  std::vector<std::vector<glm::dvec2>> flatten(const std::vector<glm::dvec2>& points, const std::vector<std::int32_t>& types) {
    if (points.empty()) return {};
    move_to(points[0]);
    std::size_t next = 1;
    for (std::size_t k = 0; k < types.size(); ++k) {
      const std::int32_t type = types[k];
      const std::size_t needs = type == 0 || type == 1 ? 1 : type == 2 ? 3 : type == 3 ? 2 : 0;
      if (needs == 0) {
        context_.warn("type " + std::to_string(k) + " is " + std::to_string(type) + ", not 0..3; the curve ends there");
        return std::move(paths_);
      }
      if (points.size() - next < needs) {
        context_.warn("type " + std::to_string(k) + " needs " + std::to_string(needs) + " more points than `point` has; the curve ends there");
        return std::move(paths_);
      }
      const glm::dvec2 current = paths_.back().back();
      if (type == 0) move_to(points[next]);
      else if (type == 1) line_to(points[next]);
      else if (type == 2) cubic(current, points[next], points[next + 1], points[next + 2]);
      else cubic(current, 2.0 * current - last_control_, points[next], points[next + 1]);
      next += needs;
    }
    if (next < points.size()) bezier(points, next);
    return std::move(paths_);
  }

 private:
  void move_to(const glm::dvec2& p) {
    paths_.push_back({p});
    last_control_ = p;
  }
  void line_to(const glm::dvec2& p) {
    paths_.back().push_back(p);
    last_control_ = p;
  }
  void cubic(const glm::dvec2& p0, const glm::dvec2& p1, const glm::dvec2& p2, const glm::dvec2& p3) {
    for (std::uint32_t k = 1; k <= segments_; ++k) {
      const double t = double(k) / segments_, u = 1.0 - t;
      paths_.back().push_back(u * u * u * p0 + 3.0 * u * u * t * p1 + 3.0 * u * t * t * p2 + t * t * t * p3);
    }
    last_control_ = p2;
  }
  // The Bézier curve of degree n from the current point through points[from..]: Bernstein
  // weights in log space, so high degrees neither overflow nor take quadratic time.
  void bezier(const std::vector<glm::dvec2>& points, std::size_t from) {
    std::vector<glm::dvec2> control{paths_.back().back()};
    control.insert(control.end(), points.begin() + std::ptrdiff_t(from), points.end());
    const std::size_t degree = control.size() - 1;
    const std::uint64_t wanted = std::uint64_t(segments_) * ((degree + 2) / 3);
    const std::uint64_t samples = std::max<std::uint64_t>(1, std::min<std::uint64_t>(wanted, (1u << 24) / (degree + 1)));
    std::vector<double> log_binomial(degree + 1);
    for (std::size_t i = 0; i <= degree; ++i)
      log_binomial[i] = std::lgamma(double(degree) + 1) - std::lgamma(double(i) + 1) - std::lgamma(double(degree - i) + 1);
    for (std::uint64_t k = 1; k < samples; ++k) {
      const double t = double(k) / double(samples);
      glm::dvec2 point(0.0);
      for (std::size_t i = 0; i <= degree; ++i)
        point += control[i] * std::exp(log_binomial[i] + double(i) * std::log(t) + double(degree - i) * std::log1p(-t));
      paths_.back().push_back(point);
    }
    paths_.back().push_back(control.back());
    last_control_ = control[degree - 1];
  }

  std::uint32_t segments_;
  Context& context_;
  std::vector<std::vector<glm::dvec2>> paths_;
  glm::dvec2 last_control_{0.0};
};

// Even-odd fill of closed sub-paths (decision C4) by horizontal slabs: between consecutive
// vertex and crossing heights no edges cross, so the edges met left to right bound trapezoids in
// pairs. Trapezoid corners are fresh vertices.
Result<void> fill_even_odd(const std::vector<std::vector<glm::dvec2>>& paths, Context& context) {
  struct Edge {
    glm::dvec2 low, high;  // low.y < high.y
    double x_at(double y) const { return low.x + (y - low.y) / (high.y - low.y) * (high.x - low.x); }
  };
  std::vector<Edge> edges;
  std::vector<double> heights;
  for (const auto& path : paths) {
    if (path.size() < 3) continue;
    for (std::size_t k = 0; k < path.size(); ++k) {
      const glm::dvec2 a = path[k], b = path[(k + 1) % path.size()];
      if (a.y == b.y) continue;
      edges.push_back(a.y < b.y ? Edge{a, b} : Edge{b, a});
      heights.push_back(a.y);
    }
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& a, const Edge& b) { return a.low.y < b.low.y; });
  std::sort(heights.begin(), heights.end());
  heights.erase(std::unique(heights.begin(), heights.end()), heights.end());
  Mesh& mesh = context.mesh();
  std::vector<const Edge*> active;
  std::vector<std::pair<double, const Edge*>> order;
  std::size_t next_edge = 0;
  std::uint64_t budget = context.options().max_work;
  auto emit = [&](double y0, double y1) -> Result<void> {
    const double middle = 0.5 * (y0 + y1);
    order.clear();
    for (const Edge* edge : active) order.emplace_back(edge->x_at(middle), edge);
    std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t k = 0; k + 1 < order.size(); k += 2) {
      const Edge& left = *order[k].second;
      const Edge& right = *order[k + 1].second;
      const glm::vec3 corners[4] = {{left.x_at(y0), y0, 0}, {right.x_at(y0), y0, 0}, {right.x_at(y1), y1, 0}, {left.x_at(y1), y1, 0}};
      M4F_TRY(context.check_vertices(mesh.positions.size() + 4, "the Curve2D fill"));
      const std::uint32_t first = std::uint32_t(mesh.positions.size());
      mesh.positions.insert(mesh.positions.end(), std::begin(corners), std::end(corners));
      if (corners[1].x > corners[0].x) mesh.indices.insert(mesh.indices.end(), {first, first + 1, first + 2});
      if (corners[2].x > corners[3].x) mesh.indices.insert(mesh.indices.end(), {first, first + 2, first + 3});
    }
    return {};
  };
  for (std::size_t h = 0; h + 1 < heights.size(); ++h) {
    double y0 = heights[h];
    const double y1 = heights[h + 1];
    active.erase(std::remove_if(active.begin(), active.end(), [&](const Edge* e) { return e->high.y <= y0; }), active.end());
    while (next_edge < edges.size() && edges[next_edge].low.y <= y0) {
      if (edges[next_edge].high.y > y0) active.push_back(&edges[next_edge]);
      ++next_edge;
    }
    while (true) {
      if (active.size() > budget) {
        return systems::make_error(Errc::LimitExceeded, "the fill needs more than " + std::to_string(context.options().max_work) + " edge steps",
                                   systems::Error::kNoOffset, context.node_name());
      }
      budget -= active.size();
      // The lowest crossing in the slab is between two edges that are neighbours just above y0.
      std::sort(active.begin(), active.end(), [&](const Edge* a, const Edge* b) {
        const double xa = a->x_at(y0), xb = b->x_at(y0);
        return xa != xb ? xa < xb : a->x_at(y1) < b->x_at(y1);
      });
      double crossing = y1;
      for (std::size_t k = 0; k + 1 < active.size(); ++k) {
        const double d0 = active[k]->x_at(y0) - active[k + 1]->x_at(y0);
        const double d1 = active[k]->x_at(y1) - active[k + 1]->x_at(y1);
        if (d1 <= 0) continue;
        const double y = y0 + (y1 - y0) * (-d0 / (d1 - d0));
        if (y > y0 + (y1 - y0) * 1e-9 && y < crossing) crossing = y;
      }
      M4F_TRY(emit(y0, crossing));
      if (crossing >= y1) break;
      y0 = crossing;
    }
  }
  return {};
}

Result<void> build_curve_2d(const Node& node, Context& context) {
  Mesh& mesh = context.mesh();
  mesh.solid = false;
  const Node* coord = child(node, "point", context.result());
  std::vector<glm::dvec2> points;
  for (const bifs::Vec2f& p : list<bifs::Vec2f>(coord, "point")) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      context.warn("a point is not a finite number; nothing is drawn");
      return {};
    }
    points.emplace_back(p.x, p.y);
  }
  float fineness = value_or(node, "fineness", 0.5f);
  if (!std::isfinite(fineness)) fineness = 0.5f;
  // fineness 0.5 gives options.curve_segments per Bézier piece, 1 twice that, 0 one segment.
  const std::uint32_t base = segments_of(context.options().curve_segments, 1);
  const auto segments = std::uint32_t(std::clamp(std::lround(2.0 * std::clamp(fineness, 0.0f, 1.0f) * base), 1l, long(2 * base)));
  CurveFlattener flattener(segments, context);
  const auto paths = flattener.flatten(points, list<std::int32_t>(&node, "type"));
  std::uint64_t total = 0;
  for (const auto& path : paths) total += path.size();
  M4F_TRY(context.check_vertices(total, "the curve"));
  M4F_TRY(fill_even_odd(paths, context));
  for (const auto& path : paths) {
    if (path.size() < 2) continue;
    M4F_TRY(context.check_vertices(mesh.positions.size() + path.size(), "the curve's outline"));
    const std::uint32_t first = std::uint32_t(mesh.positions.size());
    for (const glm::dvec2& p : path) mesh.positions.emplace_back(float(p.x), float(p.y), 0.0f);
    for (std::uint32_t k = 0; k + 1 < path.size(); ++k) mesh.outline_indices.insert(mesh.outline_indices.end(), {first + k, first + k + 1});
  }
  mesh.texcoords = bbox_texcoords_2d(mesh.positions);
  return {};
}

enum class Kind {
  Other, Box, Cone, Cylinder, ElevationGrid, Extrusion, IndexedFaceSet, IndexedLineSet, PointSet, Sphere,
  Rectangle, Circle, Curve2D, IndexedFaceSet2D, IndexedLineSet2D, PointSet2D,
};

std::optional<Kind> kind_of(const Node& node) {
  static constexpr std::pair<std::string_view, Kind> kKinds[] = {
      {"Box", Kind::Box}, {"Cone", Kind::Cone}, {"Cylinder", Kind::Cylinder}, {"ElevationGrid", Kind::ElevationGrid},
      {"Extrusion", Kind::Extrusion}, {"IndexedFaceSet", Kind::IndexedFaceSet}, {"IndexedLineSet", Kind::IndexedLineSet},
      {"PointSet", Kind::PointSet}, {"Sphere", Kind::Sphere}, {"Rectangle", Kind::Rectangle}, {"Circle", Kind::Circle},
      {"Curve2D", Kind::Curve2D}, {"IndexedFaceSet2D", Kind::IndexedFaceSet2D},
      {"IndexedLineSet2D", Kind::IndexedLineSet2D}, {"PointSet2D", Kind::PointSet2D},
  };
  static const std::vector<Kind> kinds = detail::kinds_by_tag<Kind>(kKinds, Kind::Other);
  if (node.is_proto_instance() || kinds[node.tag()] == Kind::Other) return std::nullopt;
  return kinds[node.tag()];
}

}  // namespace

bool is_tessellated_geometry(const bifs::Node& node) {
  const Node* rendered = resolve(&node, nullptr);
  return rendered != nullptr && kind_of(*rendered).has_value();
}

systems::Result<GeometryResult> build_geometry(const bifs::Node& node, const GeometryOptions& options) {
  GeometryResult result;
  result.sources.push_back(&node);
  const Node* geometry = resolve(&node, &result.sources);
  const std::optional<Kind> kind = geometry != nullptr ? kind_of(*geometry) : std::nullopt;
  if (!kind) {
    return systems::make_error(Errc::Unsupported, "not a geometry node that is tessellated",
                               systems::Error::kNoOffset, std::string(node.type_name()));
  }
  Context context(options, result, std::string(geometry->type_name()));
  const Node& g = *geometry;
  Result<void> built = [&]() -> Result<void> {
    switch (*kind) {
      case Kind::IndexedFaceSet: return build_indexed_face_set(g, false, context);
      case Kind::IndexedFaceSet2D: return build_indexed_face_set(g, true, context);
      case Kind::IndexedLineSet: return build_indexed_line_set(g, false, context);
      case Kind::IndexedLineSet2D: return build_indexed_line_set(g, true, context);
      case Kind::PointSet: return build_point_set(g, false, context);
      case Kind::PointSet2D: return build_point_set(g, true, context);
      case Kind::Box: return build_box(g, context);
      case Kind::Sphere: return build_sphere(g, context);
      case Kind::Cylinder: return build_cylinder(g, context);
      case Kind::Cone: return build_cone(g, context);
      case Kind::ElevationGrid: return build_elevation_grid(g, context);
      case Kind::Extrusion: return build_extrusion(g, context);
      case Kind::Rectangle: return build_rectangle(g, context);
      case Kind::Circle: return build_circle(g, context);
      case Kind::Curve2D: return build_curve_2d(g, context);
      case Kind::Other: break;  // kind_of never gives it
    }
    return {};
  }();
  if (!built) return std::move(built).error();
  compute_bounds(result.mesh);
  context.finish();
  return result;
}

bool refresh_vertices(GeometryResult& result) {
  if (!result.refresh) return false;
  const VertexRefresh& refresh = *result.refresh;
  const std::vector<glm::vec3> positions = coordinates_3d(refresh.coord);
  const auto& vectors = list<bifs::Vec3f>(refresh.normal, "vector");
  if (positions.size() != refresh.point_count || vectors.size() != refresh.normal_count) return false;
  std::vector<glm::dvec3> points;
  for (std::size_t f = 0, begin = 0; f < refresh.face_ends.size(); begin = refresh.face_ends[f++]) {
    points.clear();
    bool all_finite = true;
    for (std::size_t c = begin; c < refresh.face_ends[f]; ++c) {
      const glm::vec3& p = positions[refresh.corner_points[c]];
      all_finite = all_finite && finite(p);
      points.emplace_back(p);
    }
    glm::dvec3 normal(0.0);
    if (std::uint8_t(classify_face(points, all_finite, normal)) != refresh.face_states[f]) return false;
  }
  Mesh& mesh = result.mesh;
  std::vector<glm::vec2> texcoords;
  if (refresh.default_texcoords) texcoords = default_texcoords_3d(positions, refresh.corner_points);
  for (std::size_t v = 0; v < refresh.point_of_vertex.size(); ++v) {
    const std::uint32_t point = refresh.point_of_vertex[v];
    mesh.positions[v] = positions[point];
    mesh.normals[v] = given_normal(vectors[point]);
    if (refresh.default_texcoords) mesh.texcoords[v] = texcoords[point];
  }
  compute_bounds(mesh);
  return true;
}

}  // namespace m4f::compositor
