// Builds m4face's default face model, a neutral head (../shared/spec/fap-semantics.md §9), and
// writes it as a binary glTF 2.0 file plus a C++ source holding the same bytes, which the visual
// library embeds (visual/face/default_model.cpp reads them). Run by CMake at build time:
//
//   face_model_generator canonical_face_mesh.txt default_face.glb default_face_glb.cpp
//
// The face is MediaPipe's canonical face mesh (Apache-2.0, see NOTICE) with the eyes and the mouth
// cut open, the eyelids opened to the iris, the lips closed, and Loop-subdivided twice. Everything
// else (back of the head, neck, ears, hair, eyeballs, teeth, tongue, mouth cavity, skin texture)
// is built here from parametric shapes. Work is in centimetres, MediaPipe's unit; the file is in
// decimetres. Axes: y up, gaze +z, the face's left at +x (MediaPipe's own axes are the same).
//
// The glTF layout is documented in visual/face/default_model.hpp.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

namespace {

using glm::vec2;
using glm::vec3;
constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kCentimetresToModel = 0.1f;  // the model is in decimetres

struct Mesh {
  std::string name;
  std::string part;
  std::vector<vec3> positions;
  std::vector<vec3> normals;
  std::vector<vec2> texcoords;  // s right, t up; empty for untextured meshes
  std::vector<vec3> colors;     // empty for single-coloured meshes
  std::vector<std::uint32_t> triangles;
  vec3 diffuse{0.8f};
  vec3 specular{0.0f};
  float shininess = 0.2f;
  bool textured = false;

  std::uint32_t add(vec3 p, vec2 uv = {0, 0}, vec3 color = {1, 1, 1}) {
    positions.push_back(p);
    texcoords.push_back(uv);
    colors.push_back(color);
    return std::uint32_t(positions.size() - 1);
  }
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) { triangles.insert(triangles.end(), {a, b, c}); }
  void quad(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    triangle(a, b, c);
    triangle(a, c, d);
  }
};

float smoothstep(float edge0, float edge1, float x) {
  const float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

[[noreturn]] void fail(const std::string& message) {
  std::cerr << "face_model_generator: " << message << "\n";
  std::exit(1);
}

// ---- The canonical face --------------------------------------------------------------------

struct CanonicalFace {
  std::vector<vec3> positions;
  std::vector<vec2> texcoords;  // per position (the canonical mesh has one UV per vertex)
  std::vector<std::uint32_t> triangles;
};

// canonical_face_mesh.txt: '#' comment lines, "<vertices> <triangles>", then "x y z u v" per
// vertex and "a b c" per triangle (indices from 0).
CanonicalFace read_canonical_mesh(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail("cannot open " + path);
  std::string text, line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#') text += line + '\n';
  }
  std::istringstream words(text);
  std::size_t vertices = 0, triangles = 0;
  if (!(words >> vertices >> triangles) || vertices != 468) fail("expected the 468-vertex canonical face");
  CanonicalFace obj;
  for (std::size_t v = 0; v < vertices; ++v) {
    vec3 p;
    vec2 t;
    if (!(words >> p.x >> p.y >> p.z >> t.x >> t.y)) fail("short vertex list");
    obj.positions.push_back(p);
    obj.texcoords.push_back(t);
  }
  for (std::size_t k = 0; k < 3 * triangles; ++k) {
    std::uint32_t index = 0;
    if (!(words >> index) || index >= vertices) fail("bad triangle index");
    obj.triangles.push_back(index);
  }
  return obj;
}

// MediaPipe face-mesh landmark indices (mediapipe/python/solutions/face_mesh_connections.py).
constexpr std::array<std::uint32_t, 16> kRightEyeLoop{33, 246, 161, 160, 159, 158, 157, 173, 133, 155, 154, 153, 145, 144, 163, 7};
constexpr std::array<std::uint32_t, 16> kLeftEyeLoop{263, 466, 388, 387, 386, 385, 384, 398, 362, 382, 381, 380, 374, 373, 390, 249};
constexpr std::array<std::uint32_t, 11> kUpperInnerLip{78, 191, 80, 81, 82, 13, 312, 311, 310, 415, 308};
constexpr std::array<std::uint32_t, 11> kLowerInnerLip{78, 95, 88, 178, 87, 14, 317, 402, 318, 324, 308};
constexpr std::array<std::uint32_t, 11> kUpperOuterLip{61, 185, 40, 39, 37, 0, 267, 269, 270, 409, 291};
constexpr std::array<std::uint32_t, 11> kLowerOuterLip{61, 146, 91, 181, 84, 17, 314, 405, 321, 375, 291};
constexpr std::array<std::uint32_t, 10> kRightBrow{70, 63, 105, 66, 107, 55, 65, 52, 53, 46};  // upper, then lower back
constexpr std::array<std::uint32_t, 10> kLeftBrow{300, 293, 334, 296, 336, 285, 295, 282, 283, 276};
constexpr std::uint32_t kForeheadTop = 10;

// Neutral eyelids are tangent to the iris: the canonical eye is opened vertically about its own
// middle line to kEyeOpening, the change fading out over the lids.
constexpr float kEyeOpening = 1.0f;

void open_eyes(CanonicalFace& face) {
  for (const auto* loop : {&kRightEyeLoop, &kLeftEyeLoop}) {
    const vec3 upper = face.positions[(*loop)[4]], lower = face.positions[(*loop)[12]];
    const vec3 inner = face.positions[(*loop)[8]], outer = face.positions[(*loop)[0]];
    const float middle = (upper.y + lower.y) / 2, half_width = std::abs(outer.x - inner.x) / 2;
    const float centre_x = (outer.x + inner.x) / 2;
    const float scale = kEyeOpening / (upper.y - lower.y);
    for (vec3& p : face.positions) {
      const float dx = (p.x - centre_x) / (half_width * 1.6f), dy = (p.y - middle) / 1.6f;
      const float weight = 1 - smoothstep(0.55f, 1.0f, std::sqrt(dx * dx + dy * dy));
      if (weight <= 0 || p.z < upper.z - 2.0f) continue;
      p.y = middle + (p.y - middle) * (1 + (scale - 1) * weight);
    }
  }
}

// Neutral lips touch: each inner-contour pair meets at its midpoint, the lips following with a
// falloff; the corners stay.
void close_lips(CanonicalFace& face) {
  std::vector<vec3> offsets(kUpperInnerLip.size());
  for (std::size_t i = 0; i < kUpperInnerLip.size(); ++i) {
    const vec3 middle = (face.positions[kUpperInnerLip[i]] + face.positions[kLowerInnerLip[i]]) / 2.0f;
    offsets[i] = middle - face.positions[kUpperInnerLip[i]];
  }
  const float line = (face.positions[kUpperInnerLip[5]].y + face.positions[kLowerInnerLip[5]].y) / 2;
  const std::vector<vec3> before = face.positions;
  for (std::size_t v = 0; v < before.size(); ++v) {
    const bool upper = before[v].y > line;
    const auto& contour = upper ? kUpperInnerLip : kLowerInnerLip;
    float nearest = 1e9f;
    std::size_t at = 0;
    for (std::size_t i = 0; i < contour.size(); ++i) {
      const float d = glm::distance(before[v], before[contour[i]]);
      if (d < nearest) nearest = d, at = i;
    }
    const float weight = std::exp(-(nearest / 0.45f) * (nearest / 0.45f));
    face.positions[v] += (upper ? offsets[at] : -offsets[at]) * weight;
  }
  for (std::size_t i = 0; i < kUpperInnerLip.size(); ++i) {
    const vec3 middle = (before[kUpperInnerLip[i]] + before[kLowerInnerLip[i]]) / 2.0f;
    face.positions[kUpperInnerLip[i]] = middle;
    face.positions[kLowerInnerLip[i]] = middle;
  }
}

// Drops the triangles that span an opening: those with all three corners on its contour.
void cut_opening(CanonicalFace& face, const std::set<std::uint32_t>& contour) {
  std::vector<std::uint32_t> kept;
  for (std::size_t t = 0; t < face.triangles.size(); t += 3) {
    if (contour.count(face.triangles[t]) && contour.count(face.triangles[t + 1]) && contour.count(face.triangles[t + 2])) continue;
    kept.insert(kept.end(), face.triangles.begin() + std::ptrdiff_t(t), face.triangles.begin() + std::ptrdiff_t(t) + 3);
  }
  face.triangles = std::move(kept);
}

// One step of Loop subdivision (Loop 1987) with boundary curves as cubic B-splines; `corners`
// keep their place. Old vertices keep their indices. Texture coordinates interpolate linearly.
void loop_subdivide(CanonicalFace& face, const std::set<std::uint32_t>& corners) {
  const std::size_t n = face.positions.size();
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> opposite;  // edge → far corners
  for (std::size_t t = 0; t < face.triangles.size(); t += 3) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = face.triangles[t + k], b = face.triangles[t + (k + 1) % 3], c = face.triangles[t + (k + 2) % 3];
      opposite[{std::min(a, b), std::max(a, b)}].push_back(c);
    }
  }
  std::vector<std::set<std::uint32_t>> neighbours(n), boundary_neighbours(n);
  for (const auto& [edge, far] : opposite) {
    neighbours[edge.first].insert(edge.second);
    neighbours[edge.second].insert(edge.first);
    if (far.size() == 1) {
      boundary_neighbours[edge.first].insert(edge.second);
      boundary_neighbours[edge.second].insert(edge.first);
    }
  }
  std::vector<vec3> positions(n);
  for (std::uint32_t v = 0; v < n; ++v) {
    const vec3 p = face.positions[v];
    if (corners.count(v) || neighbours[v].empty()) {
      positions[v] = p;
    } else if (!boundary_neighbours[v].empty()) {
      vec3 sum(0);
      for (auto w : boundary_neighbours[v]) sum += face.positions[w];
      positions[v] = 0.75f * p + 0.125f * sum * (2.0f / float(boundary_neighbours[v].size()));
    } else {
      const float k = float(neighbours[v].size());
      const float beta = k == 3 ? 3.0f / 16 : 3.0f / (8 * k);
      vec3 sum(0);
      for (auto w : neighbours[v]) sum += face.positions[w];
      positions[v] = (1 - k * beta) * p + beta * sum;
    }
  }
  std::vector<vec2> texcoords = face.texcoords;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoint;
  for (const auto& [edge, far] : opposite) {
    const vec3 a = face.positions[edge.first], b = face.positions[edge.second];
    vec3 p = (a + b) / 2.0f;
    if (far.size() == 2) p = 0.375f * (a + b) + 0.125f * (face.positions[far[0]] + face.positions[far[1]]);
    midpoint[edge] = std::uint32_t(positions.size());
    positions.push_back(p);
    texcoords.push_back((face.texcoords[edge.first] + face.texcoords[edge.second]) / 2.0f);
  }
  std::vector<std::uint32_t> triangles;
  for (std::size_t t = 0; t < face.triangles.size(); t += 3) {
    const std::uint32_t a = face.triangles[t], b = face.triangles[t + 1], c = face.triangles[t + 2];
    const auto mid = [&](std::uint32_t x, std::uint32_t y) { return midpoint.at({std::min(x, y), std::max(x, y)}); };
    const std::uint32_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    triangles.insert(triangles.end(), {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca});
  }
  face.positions = std::move(positions);
  face.texcoords = std::move(texcoords);
  face.triangles = std::move(triangles);
}

// The boundary loop through `start`, in the direction its triangles run (so that the surface is
// on the left of each step seen from outside).
std::vector<std::uint32_t> boundary_loop(const std::vector<std::uint32_t>& triangles, std::uint32_t start) {
  std::set<std::pair<std::uint32_t, std::uint32_t>> directed;
  for (std::size_t t = 0; t < triangles.size(); t += 3) {
    for (int k = 0; k < 3; ++k) directed.insert({triangles[t + k], triangles[t + (k + 1) % 3]});
  }
  std::map<std::uint32_t, std::uint32_t> next;
  for (const auto& [a, b] : directed) {
    if (!directed.count({b, a})) next[a] = b;
  }
  if (!next.count(start)) fail("vertex " + std::to_string(start) + " is not on a boundary");
  std::vector<std::uint32_t> loop{start};
  for (std::uint32_t v = next.at(start); v != start; v = next.at(v)) {
    loop.push_back(v);
    if (loop.size() > triangles.size()) fail("boundary does not close");
  }
  return loop;
}

// ---- The head --------------------------------------------------------------------------------

// Head proportions in cm around kHeadCentre (chin at y −9.4 from the canonical face, crown at
// +13.4: 2.28 dm chin to crown).
constexpr vec3 kHeadCentre{0, 1.0f, -4.5f};
constexpr float kHeadHalfWidth = 7.6f, kHeadUp = 12.4f, kHeadDown = 9.0f, kHeadBack = 10.2f, kHeadFront = 9.0f;
constexpr float kNeckCentreZ = -5.4f, kNeckHalfWidth = 5.2f, kNeckHalfDepth = 5.7f, kNeckBottom = -21.0f;

float head_radius(vec3 d) {
  const float ay = d.y > 0 ? kHeadUp : kHeadDown, az = d.z < 0 ? kHeadBack : kHeadFront;
  return 1 / std::sqrt((d.x / kHeadHalfWidth) * (d.x / kHeadHalfWidth) + (d.y / ay) * (d.y / ay) + (d.z / az) * (d.z / az));
}

// Where the path leaving the face oval at angle `alpha` (around the face, 0 = face's left, π/2
// = top) reaches the neck: the forehead's path ends at the nape, the chin's at the throat.
vec3 neck_point(float alpha, float y, float flare) {
  return {flare * kNeckHalfWidth * std::cos(alpha), y, kNeckCentreZ - flare * kNeckHalfDepth * std::sin(alpha)};
}
float neck_junction_height(float alpha) { return -7.3f + 3.8f * std::sin(alpha); }

struct Loft {
  std::vector<std::vector<std::uint32_t>> rings;  // rings[0] is the face oval
};

constexpr int kHeadRings = 34, kNeckRings = 10;

Loft loft_back_of_head(Mesh& skin, const std::vector<std::uint32_t>& oval, const std::vector<vec3>& outward) {
  Loft loft;
  loft.rings.push_back(oval);
  const float face_middle_y = -0.5f;
  std::vector<std::vector<vec3>> paths;
  for (std::size_t i = 0; i < oval.size(); ++i) {
    const vec3 b = skin.positions[oval[i]];
    float alpha = std::atan2(b.y - face_middle_y, b.x);
    if (std::abs(b.x) < 1e-4f) alpha = b.y > face_middle_y ? kPi / 2 : -kPi / 2;
    const vec3 junction = neck_point(alpha, neck_junction_height(alpha), 1.0f);
    const vec3 d0 = glm::normalize(b - kHeadCentre), d1 = glm::normalize(junction - kHeadCentre);
    const float r0 = glm::length(b - kHeadCentre), r1 = glm::length(junction - kHeadCentre);
    // The path bulges outward over the skull: its middle direction leans toward `bias`.
    const vec3 bias = glm::normalize(vec3(std::cos(alpha), std::sin(alpha), -0.3f));
    const vec3 middle = glm::normalize(d0 + d1 + bias);
    const vec3 control = 2.0f * middle - 0.5f * (d0 + d1);
    // Paths over the skull follow the head's ellipsoid between their ends; those under the jaw,
    // where the ellipsoid says nothing, go from end to end with a slight outward bulge.
    const float skull = smoothstep(-0.3f, 0.5f, std::sin(alpha));
    std::vector<vec3> path;
    for (int k = 1; k <= kHeadRings; ++k) {
      const float t = float(k) / kHeadRings;
      const vec3 d = glm::normalize((1 - t) * (1 - t) * d0 + 2 * t * (1 - t) * control + t * t * d1);
      const float w0 = 1 - smoothstep(0.0f, 0.6f, t), w1 = smoothstep(0.55f, 1.0f, t);
      const float over_skull = head_radius(d) + w0 * (r0 - head_radius(d0)) + w1 * (r1 - head_radius(d1));
      const float under_jaw = r0 + (r1 - r0) * t + 0.8f * t * (1 - t);
      vec3 p = kHeadCentre + (skull * over_skull + (1 - skull) * under_jaw) * d;
      // Leave the face along its own surface, for a smooth join.
      const float along = smoothstep(0.25f, 0.0f, t);
      p = glm::mix(p, b + outward[i] * (glm::distance(p, b)), along * 0.8f);
      path.push_back(p);
    }
    for (int k = 1; k <= kNeckRings; ++k) {
      const float t = float(k) / kNeckRings;
      const float y = neck_junction_height(alpha) + (kNeckBottom - neck_junction_height(alpha)) * t;
      path.push_back(neck_point(alpha, y, 1.0f + 0.08f * t * t));
    }
    paths.push_back(std::move(path));
  }
  for (std::size_t k = 0; k < paths[0].size(); ++k) {
    std::vector<std::uint32_t> ring;
    for (std::size_t i = 0; i < paths.size(); ++i) ring.push_back(skin.add(paths[i][k], skin.texcoords[oval[i]]));
    loft.rings.push_back(std::move(ring));
  }
  const std::size_t m = oval.size();
  // The oval runs with the face on its left (seen from outside), so the loft continues to its right.
  for (std::size_t k = 0; k + 1 < loft.rings.size(); ++k) {
    const auto& a = loft.rings[k];
    const auto& b = loft.rings[k + 1];
    for (std::size_t i = 0; i < m; ++i) {
      const std::size_t j = (i + 1) % m;
      skin.quad(a[j], a[i], b[i], b[j]);
    }
  }
  const std::uint32_t cap_centre = skin.add({0, kNeckBottom, kNeckCentreZ}, skin.texcoords[oval[0]]);
  const auto& last = loft.rings.back();
  for (std::size_t i = 0; i < m; ++i) skin.triangle(last[(i + 1) % m], last[i], cap_centre);
  return loft;
}

// Taubin smoothing (λ|μ, no shrinking) of the given vertices over the mesh's edges.
void smooth(Mesh& mesh, const std::vector<std::uint32_t>& movable, int iterations) {
  std::vector<std::set<std::uint32_t>> neighbours(mesh.positions.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); t += 3) {
    for (int k = 0; k < 3; ++k) {
      const auto a = mesh.triangles[t + k], b = mesh.triangles[t + (k + 1) % 3];
      neighbours[a].insert(b);
      neighbours[b].insert(a);
    }
  }
  for (int it = 0; it < 2 * iterations; ++it) {
    const float factor = it % 2 == 0 ? 0.5f : -0.53f;
    std::vector<vec3> moved = mesh.positions;
    for (auto v : movable) {
      vec3 mean(0);
      for (auto w : neighbours[v]) mean += mesh.positions[w];
      mean /= float(neighbours[v].size());
      moved[v] = mesh.positions[v] + factor * (mean - mesh.positions[v]);
    }
    mesh.positions = std::move(moved);
  }
}

// The canonical mesh's triangulation is not quite mirror-symmetric, so subdividing leaves left and
// right a fraction of a millimetre apart, and smoothing drifts them further. The mirror partners
// are found before smoothing (the nearest vertex to the mirrored position, within `reach`);
// afterwards each vertex meets its partner halfway, which makes the pairs and the midline exact.
std::vector<std::int64_t> mirror_partners(const Mesh& mesh, float reach) {
  const float cell = reach;
  const auto key = [](int x, int y, int z) { return (std::int64_t(x) * 73856093) ^ (std::int64_t(y) * 19349663) ^ (std::int64_t(z) * 83492791); };
  const auto cell_of = [&](float x) { return int(std::floor(x / cell)); };
  std::map<std::int64_t, std::vector<std::uint32_t>> grid;
  for (std::uint32_t v = 0; v < mesh.positions.size(); ++v) {
    const vec3 p = mesh.positions[v];
    grid[key(cell_of(p.x), cell_of(p.y), cell_of(p.z))].push_back(v);
  }
  std::vector<std::int64_t> partners(mesh.positions.size(), -1);
  for (std::uint32_t v = 0; v < mesh.positions.size(); ++v) {
    const vec3 mirrored{-mesh.positions[v].x, mesh.positions[v].y, mesh.positions[v].z};
    float best = reach;
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(key(cell_of(mirrored.x) + dx, cell_of(mirrored.y) + dy, cell_of(mirrored.z) + dz));
          if (it == grid.end()) continue;
          for (auto w : it->second) {
            const float d = glm::distance(mesh.positions[w], mirrored);
            if (d < best) best = d, partners[v] = w;
          }
        }
      }
    }
  }
  return partners;
}

void symmetrize(Mesh& mesh, const std::vector<std::int64_t>& partners) {
  const std::vector<vec3> before = mesh.positions;
  for (std::size_t v = 0; v < partners.size(); ++v) {
    if (partners[v] < 0) continue;
    const vec3 other = before[std::size_t(partners[v])];
    mesh.positions[v] = (before[v] + vec3(-other.x, other.y, other.z)) / 2.0f;
  }
}

// Extrudes an opening's contour inward to the given offsets, so that the lids and lips have a
// rounded inner edge and no gap shows past them; the new rings take the contour's texture
// coordinates. Returns the rings.
std::vector<std::vector<std::uint32_t>> extrude_contour(Mesh& mesh, const std::vector<std::uint32_t>& contour,
                                                         const std::vector<std::vector<vec3>>& ring_points) {
  std::vector<std::vector<std::uint32_t>> rings{contour};
  for (const auto& points : ring_points) {
    std::vector<std::uint32_t> ring;
    for (std::size_t i = 0; i < points.size(); ++i) ring.push_back(mesh.add(points[i], mesh.texcoords[contour[i]]));
    rings.push_back(std::move(ring));
  }
  const std::size_t m = contour.size();
  for (std::size_t k = 0; k + 1 < rings.size(); ++k) {
    for (std::size_t i = 0; i < m; ++i) {
      const std::size_t j = (i + 1) % m;
      mesh.quad(rings[k][j], rings[k][i], rings[k + 1][i], rings[k + 1][j]);
    }
  }
  return rings;
}

// ---- Ears ------------------------------------------------------------------------------------

// The face's left ear, a flattened shell with helix rim, antihelix and concha, standing out more
// at the back than at the front; the right ear is its mirror image. Vertex (ring, segment) order.
constexpr int kEarRings = 20, kEarSegments = 48;
struct Ear {
  std::uint32_t first = 0;  // index of its first vertex in the skin mesh
  std::uint32_t rim(int segment) const { return first + 1 + std::uint32_t(kEarRings / 2 - 1) * kEarSegments + std::uint32_t(segment); }
};

Ear add_ear(Mesh& skin, bool left, vec2 plain_uv) {
  const float side = left ? 1.0f : -1.0f;
  const vec3 centre{side * 7.2f, 0.7f, -4.5f};
  const float half_height = 3.1f, half_width = 1.75f;
  const float tilt = 0.25f;  // the ear leans back
  const vec3 up = glm::normalize(vec3(0, std::cos(tilt), -std::sin(tilt)));
  const vec3 back = glm::normalize(vec3(0, -std::sin(tilt), -std::cos(tilt)));
  const vec3 out{side, 0, 0};
  const auto point = [&](float rho, float theta, float lateral) {
    const float u = std::sin(theta), w = std::cos(theta);
    const float lobe = u < 0 ? 1 - 0.3f * u * u : 1.0f;  // narrower toward the lobe
    const float wn = rho * w;                            // −1 front … +1 back
    const float stand = 0.3f + 1.5f * smoothstep(-1.0f, 1.0f, wn) * smoothstep(-1.0f, 0.2f, rho * u);
    float relief = 0;
    if (lateral > 0) {
      relief = 0.35f * std::exp(-std::pow((rho - 0.86f) / 0.09f, 2.0f)) + 0.15f * std::exp(-std::pow((rho - 0.6f) / 0.08f, 2.0f)) -
               0.45f * (1 - smoothstep(0.25f, 0.5f, rho));
    }
    const float n = stand + lateral * (0.22f + relief) - (lateral < 0 ? 1.2f * -lateral * (1 - rho * rho) : 0.0f);
    return centre + up * (half_height * rho * u) + back * (half_width * lobe * wn) + out * n;
  };
  Ear ear;
  ear.first = std::uint32_t(skin.positions.size());
  // Rings from the lateral pole (concha) over the rim to the medial pole (inside the head).
  const std::uint32_t lateral_pole = skin.add(point(0, 0, 1), plain_uv);
  for (int r = 1; r < kEarRings; ++r) {
    const float phi = kPi * float(r) / kEarRings;
    const float rho = std::sin(phi), lateral = std::cos(phi);
    for (int s = 0; s < kEarSegments; ++s) skin.add(point(rho, 2 * kPi * float(s) / kEarSegments, lateral), plain_uv);
  }
  const std::uint32_t medial_pole = skin.add(point(0, 0, -1), plain_uv);
  const auto at = [&](int r, int s) { return ear.first + 1 + std::uint32_t(r - 1) * kEarSegments + std::uint32_t(s % kEarSegments); };
  const auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) { left ? skin.triangle(a, b, c) : skin.triangle(a, c, b); };
  for (int s = 0; s < kEarSegments; ++s) {
    tri(lateral_pole, at(1, s), at(1, s + 1));
    for (int r = 1; r + 1 < kEarRings; ++r) {
      tri(at(r, s), at(r + 1, s), at(r + 1, s + 1));
      tri(at(r, s), at(r + 1, s + 1), at(r, s + 1));
    }
    tri(medial_pole, at(kEarRings - 1, s + 1), at(kEarRings - 1, s));
  }
  return ear;
}

// ---- Round parts -----------------------------------------------------------------------------

// A sphere-like surface: rings at the given polar angles about +z (0 = front pole, π = back
// pole), `segments` points per ring, `shape` mapping a unit direction to a point, colours per
// ring. Triangles face outward when the angles increase, inward when they decrease.
template <typename Shape>
std::vector<std::vector<std::uint32_t>> add_rings(Mesh& mesh, const std::vector<float>& polar, const std::vector<vec3>& ring_colors,
                                                  int segments, Shape shape) {
  std::vector<std::vector<std::uint32_t>> rings;
  for (std::size_t r = 0; r < polar.size(); ++r) {
    const float theta = polar[r];
    std::vector<std::uint32_t> ring;
    const int count = (theta <= 1e-6f || theta >= kPi - 1e-6f) ? 1 : segments;
    for (int s = 0; s < count; ++s) {
      const float phi = 2 * kPi * float(s) / float(segments);
      ring.push_back(mesh.add(shape(vec3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta))), {0, 0}, ring_colors[r]));
    }
    rings.push_back(std::move(ring));
  }
  for (std::size_t r = 0; r + 1 < rings.size(); ++r) {
    const auto& a = rings[r];
    const auto& b = rings[r + 1];
    if (std::abs(polar[r] - polar[r + 1]) < 1e-5f) continue;  // a colour seam: two rings in one place
    for (int s = 0; s < segments; ++s) {
      const auto i = std::size_t(s), j = std::size_t((s + 1) % segments);
      if (a.size() == 1) {
        mesh.triangle(a[0], b[i], b[j]);
      } else if (b.size() == 1) {
        mesh.triangle(a[i], b[0], a[j]);
      } else {
        mesh.triangle(a[i], b[i], b[j]);
        mesh.triangle(a[i], b[j], a[j]);
      }
    }
  }
  return rings;
}

constexpr int kSegments = 48;

struct Eyeball {
  vec3 centre;
  float radius = 0, iris_radius = 0;
};

// Sclera, iris and pupil as rings about the gaze axis; the pupil's diameter is a third of the
// iris's (the neutral face). The colour seams are doubled rings, so the edges stay sharp.
Mesh make_eyeball(const std::string& name, const std::string& part, const Eyeball& eye) {
  Mesh mesh;
  mesh.name = name;
  mesh.part = part;
  mesh.diffuse = vec3(1);
  mesh.specular = vec3(0.6f);
  mesh.shininess = 0.7f;
  const float iris = std::asin(eye.iris_radius / eye.radius), pupil = std::asin(eye.iris_radius / 3 / eye.radius);
  const vec3 black{0.02f, 0.02f, 0.025f}, iris_inner{0.18f, 0.24f, 0.3f}, iris_outer{0.28f, 0.4f, 0.52f}, limbus{0.12f, 0.16f, 0.2f};
  const vec3 sclera{0.93f, 0.91f, 0.88f};
  std::vector<float> polar{0, pupil * 0.5f, pupil, pupil};
  std::vector<vec3> colors{black, black, black, iris_inner};
  for (int k = 1; k <= 4; ++k) {
    polar.push_back(pupil + (iris - pupil) * float(k) / 4);
    colors.push_back(glm::mix(iris_inner, iris_outer, float(k) / 4));
  }
  colors.back() = limbus;
  polar.push_back(iris);
  colors.push_back(sclera);
  for (int k = 1; k <= 14; ++k) {
    polar.push_back(iris + (kPi - iris) * float(k) / 14);
    colors.push_back(sclera);
  }
  add_rings(mesh, polar, colors, kSegments, [&](vec3 d) { return eye.centre + eye.radius * d; });
  mesh.texcoords.clear();
  return mesh;
}

// ---- Teeth, tongue, mouth cavity ---------------------------------------------------------------

constexpr float kTeethFrontDepth = 0.75f;  // the lips' contact line's depth in front of the teeth
constexpr float kTeethArchHalfWidth = 2.3f, kTeethArchDepth = 3.4f, kToothThickness = 0.65f;
constexpr int kArchSamples = 49;           // odd: one sample on the midline

struct Teeth {
  Mesh mesh;
  std::uint32_t occlusal_middle = 0;  // front occlusal edge on the midline (9.10 or 9.11)
  std::uint32_t gum_middle = 0;       // front edge away from the bite on the midline (9.8 or 9.9)
};

// A dental arch: a rounded band swept along a parabola, `height` above (upper) or below the bite.
Teeth make_teeth(bool upper, vec3 bite_front, float height) {
  Teeth teeth;
  teeth.mesh.name = upper ? "TeethUpper" : "TeethLower";
  teeth.mesh.part = teeth.mesh.name;
  teeth.mesh.diffuse = vec3(1);
  teeth.mesh.specular = vec3(0.4f);
  teeth.mesh.shininess = 0.5f;
  const float dir = upper ? 1.0f : -1.0f;
  // Cross-section (outward offset, height from the bite): a loop starting at the front bite edge.
  const std::vector<vec2> section{{0, 0}, {0.02f, 0.5f}, {0, 1}, {-0.5f, 1.04f}, {-1, 1}, {-1.02f, 0.5f}, {-1, 0}, {-0.5f, -0.03f}};
  const vec3 gum{0.78f, 0.42f, 0.42f}, enamel{0.95f, 0.93f, 0.86f}, gap{0.72f, 0.68f, 0.6f};
  std::vector<std::vector<std::uint32_t>> rings;
  for (int i = 0; i < kArchSamples; ++i) {
    const float s = 2 * float(i) / (kArchSamples - 1) - 1;  // −1 right … +1 left
    const float x = kTeethArchHalfWidth * s, z = bite_front.z - kTeethArchDepth * s * s;
    const vec3 along = glm::normalize(vec3(kTeethArchHalfWidth, 0, -2 * kTeethArchDepth * s));
    const vec3 outward = glm::normalize(glm::cross(along, vec3(0, 1, 0)));
    // Tooth boundaries every ~0.8 cm of arch show as a slightly darker line.
    const float arc = std::asinh(2 * kTeethArchDepth * s / kTeethArchHalfWidth);
    const float tooth = std::abs(std::sin(arc * 2.2f));
    std::vector<std::uint32_t> ring;
    for (const vec2& c : section) {
      const vec3 p = vec3(x, bite_front.y, z) + outward * (c.x * kToothThickness) + vec3(0, dir * c.y * height, 0);
      const vec3 color = c.y > 0.9f ? gum : glm::mix(gap, enamel, smoothstep(0.0f, 0.25f, tooth));
      ring.push_back(teeth.mesh.add(p, {0, 0}, color));
    }
    rings.push_back(std::move(ring));
  }
  const std::size_t m = section.size();
  const auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) { upper ? teeth.mesh.triangle(a, c, b) : teeth.mesh.triangle(a, b, c); };
  for (std::size_t i = 0; i + 1 < rings.size(); ++i) {
    for (std::size_t k = 0; k < m; ++k) {
      const std::size_t l = (k + 1) % m;
      tri(rings[i][k], rings[i][l], rings[i + 1][l]);
      tri(rings[i][k], rings[i + 1][l], rings[i + 1][k]);
    }
  }
  for (std::size_t k = 1; k + 1 < m; ++k) {  // end caps
    tri(rings.front()[0], rings.front()[k + 1], rings.front()[k]);
    tri(rings.back()[0], rings.back()[k], rings.back()[k + 1]);
  }
  teeth.occlusal_middle = rings[kArchSamples / 2][0];
  teeth.gum_middle = rings[kArchSamples / 2][2];
  teeth.mesh.texcoords.clear();
  return teeth;
}

struct Tongue {
  Mesh mesh;
  std::uint32_t tip = 0, body = 0, left = 0, right = 0;
};

// Flat and horizontal, its tip rising to the boundary between the teeth.
Tongue make_tongue(vec3 tip) {
  Tongue tongue;
  tongue.mesh.name = "Tongue";
  tongue.mesh.part = "Tongue";
  tongue.mesh.diffuse = {0.75f, 0.36f, 0.38f};
  tongue.mesh.specular = vec3(0.3f);
  tongue.mesh.shininess = 0.4f;
  const float length = 2.4f, half_width = 1.45f, half_height = 0.42f;
  const vec3 centre = tip - vec3(0, half_height * 0.9f, length);
  std::vector<float> polar;
  for (int k = 0; k <= 16; ++k) polar.push_back(kPi * float(k) / 16);
  const auto rings = add_rings(tongue.mesh, polar, std::vector<vec3>(polar.size(), vec3(1)), kSegments, [&](vec3 d) {
    const float front = std::max(0.0f, d.z);
    const float flat = d.y > 0 ? 0.55f : 1.0f;  // the top is flatter than the underside
    return centre + vec3(half_width * d.x, half_height * flat * d.y + half_height * 0.9f * front * front, length * d.z);
  });
  tongue.tip = rings[0][0];
  tongue.body = rings[8][kSegments / 4];   // top of the middle ring
  tongue.left = rings[5][0];               // widest front-middle ring, +x
  tongue.right = rings[5][kSegments / 2];
  tongue.mesh.texcoords.clear();
  tongue.mesh.colors.clear();
  return tongue;
}

// The dark inside of the mouth: a bowl seen from inside, its rim just behind the lips.
Mesh make_mouth_cavity(vec3 bite_front) {
  Mesh mesh;
  mesh.name = "MouthCavity";
  mesh.part = "MouthCavity";
  mesh.diffuse = {0.22f, 0.06f, 0.07f};
  const vec3 centre{0, bite_front.y - 0.4f, bite_front.z - 3.6f};
  std::vector<float> polar;
  // From the back pole to 60° off the front pole: decreasing angles, so the bowl faces inward.
  for (int k = 0; k <= 12; ++k) polar.push_back(kPi - (2 * kPi / 3) * float(k) / 12);
  add_rings(mesh, polar, std::vector<vec3>(polar.size(), vec3(1)), kSegments, [&](vec3 d) {
    return centre + vec3(3.0f * d.x, (d.y > 0 ? 2.1f : 3.3f) * d.y, 4.0f * d.z);
  });
  mesh.texcoords.clear();
  mesh.colors.clear();
  return mesh;
}

// ---- Skin texture ------------------------------------------------------------------------------

constexpr int kTextureSize = 1024;
constexpr vec2 kPlainSkinUv{0.03f, 0.03f};  // a texel of bare skin, for the parts without a face UV

float polygon_distance(vec2 p, const std::vector<vec2>& polygon) {  // signed: negative inside
  float best = 1e9f;
  bool inside = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const vec2 a = polygon[j], b = polygon[i];
    const vec2 ab = b - a;
    const float t = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0f, 1.0f);
    best = std::min(best, glm::length(p - (a + t * ab)));
    if ((a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x)) inside = !inside;
  }
  return inside ? -best : best;
}

// A closed Catmull-Rom curve through the points, `samples` per span: the landmark outlines would
// otherwise show as polygons.
std::vector<vec2> rounded(const std::vector<vec2>& points, int samples) {
  std::vector<vec2> out;
  const std::size_t n = points.size();
  for (std::size_t i = 0; i < n; ++i) {
    const vec2 p0 = points[(i + n - 1) % n], p1 = points[i], p2 = points[(i + 1) % n], p3 = points[(i + 2) % n];
    for (int k = 0; k < samples; ++k) {
      const float t = float(k) / float(samples), t2 = t * t, t3 = t2 * t;
      out.push_back(0.5f * (2.0f * p1 + (p2 - p0) * t + (2.0f * p0 - 5.0f * p1 + 4.0f * p2 - p3) * t2 + (3.0f * p1 - p0 - 3.0f * p2 + p3) * t3));
    }
  }
  return out;
}

float polyline_distance(vec2 p, const std::vector<vec2>& line) {
  float best = 1e9f;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const vec2 ab = line[i + 1] - line[i];
    const float t = std::clamp(glm::dot(p - line[i], ab) / glm::dot(ab, ab), 0.0f, 1.0f);
    best = std::min(best, glm::length(p - (line[i] + t * ab)));
  }
  return best;
}

// Skin tone, red lips, dark eyebrows, lash lines and faint cheeks, painted in the canonical
// face's texture space from its landmarks' UVs; rows top first (t = 1 at the top).
std::vector<std::uint8_t> paint_skin(const CanonicalFace& face) {
  const auto uvs = [&](auto indices) {
    std::vector<vec2> out;
    for (auto i : indices) out.push_back(face.texcoords[i]);
    return out;
  };
  std::vector<vec2> lips = uvs(kUpperOuterLip);
  for (auto it = kLowerOuterLip.rbegin() + 1; it + 1 != kLowerOuterLip.rend(); ++it) lips.push_back(face.texcoords[*it]);
  // The canonical brows are broad: their lower edge is drawn 40 % of the way up.
  std::vector<vec2> brows[2] = {uvs(kRightBrow), uvs(kLeftBrow)};
  for (auto& b : brows) {
    for (std::size_t k = 5; k < 10; ++k) b[k] = glm::mix(b[k], b[9 - k], 0.4f);
  }
  std::vector<vec2> lashes[2];
  for (int e = 0; e < 2; ++e) {
    const auto& loop = e == 0 ? kRightEyeLoop : kLeftEyeLoop;
    for (int k = 0; k <= 8; ++k) lashes[e].push_back(face.texcoords[loop[std::size_t(k)]]);
  }
  lips = rounded(lips, 6);
  for (auto& b : brows) b = rounded(b, 6);
  const vec2 cheeks[2] = {face.texcoords[50], face.texcoords[280]};
  const vec3 skin{0.86f, 0.66f, 0.55f}, lip{0.70f, 0.33f, 0.33f}, brow{0.23f, 0.15f, 0.1f}, lash{0.2f, 0.13f, 0.1f}, blush{0.85f, 0.5f, 0.45f};
  // Only texels near an outline's bounding box can be changed by it.
  std::map<const std::vector<vec2>*, std::pair<vec2, vec2>> boxes;
  for (const auto* outline : {&lips, &brows[0], &brows[1], &lashes[0], &lashes[1]}) {
    vec2 lo(1e9f), hi(-1e9f);
    for (const vec2& q : *outline) lo = glm::min(lo, q), hi = glm::max(hi, q);
    boxes[outline] = {lo - vec2(0.01f), hi + vec2(0.01f)};
  }
  const auto near = [&](vec2 p, const std::vector<vec2>& outline) {
    const auto& [lo, hi] = boxes.at(&outline);
    return p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y;
  };
  std::vector<std::uint8_t> pixels(std::size_t(kTextureSize) * kTextureSize * 3);
  for (int row = 0; row < kTextureSize; ++row) {
    for (int col = 0; col < kTextureSize; ++col) {
      const vec2 p{(float(col) + 0.5f) / kTextureSize, 1 - (float(row) + 0.5f) / kTextureSize};
      vec3 c = skin;
      for (const vec2& cheek : cheeks) {
        const float d = glm::length(p - cheek);
        c = glm::mix(c, blush, 0.35f * std::exp(-(d / 0.06f) * (d / 0.06f)));
      }
      if (near(p, lips)) c = glm::mix(c, lip, 1 - smoothstep(-0.002f, 0.003f, polygon_distance(p, lips)));
      for (const auto& b : brows) {
        if (near(p, b)) c = glm::mix(c, brow, 0.92f * (1 - smoothstep(-0.004f, 0.003f, polygon_distance(p, b))));
      }
      for (const auto& l : lashes) {
        if (near(p, l)) c = glm::mix(c, lash, 1 - smoothstep(0.002f, 0.005f, polyline_distance(p, l)));
      }
      const std::size_t at = (std::size_t(row) * kTextureSize + std::size_t(col)) * 3;
      for (int k = 0; k < 3; ++k) pixels[at + std::size_t(k)] = std::uint8_t(std::lround(std::clamp(c[k], 0.0f, 1.0f) * 255));
    }
  }
  return pixels;
}

// ---- Normals, feature points, output -------------------------------------------------------------

void compute_normals(Mesh& mesh) {
  mesh.normals.assign(mesh.positions.size(), vec3(0));
  for (std::size_t t = 0; t < mesh.triangles.size(); t += 3) {
    const auto a = mesh.triangles[t], b = mesh.triangles[t + 1], c = mesh.triangles[t + 2];
    const vec3 n = glm::cross(mesh.positions[b] - mesh.positions[a], mesh.positions[c] - mesh.positions[a]);
    mesh.normals[a] += n;
    mesh.normals[b] += n;
    mesh.normals[c] += n;
  }
  for (auto& n : mesh.normals) {
    if (glm::length(n) < 1e-12f) fail(mesh.name + ": a vertex without a triangle");
    n = glm::normalize(n);
  }
}

struct PointRef {
  std::uint32_t mesh, vertex;
};

std::uint32_t nearest(const Mesh& mesh, vec3 target, std::uint32_t begin, std::uint32_t end, bool front_only = false) {
  float best = 1e30f;
  std::uint32_t at = begin;
  for (std::uint32_t v = begin; v < end; ++v) {
    if (front_only && mesh.normals[v].z < 0.3f) continue;
    const vec3 d = mesh.positions[v] - target;
    const float dist = front_only ? d.x * d.x + d.y * d.y : glm::dot(d, d);
    if (dist < best) best = dist, at = v;
  }
  return at;
}

void align4(std::vector<std::uint8_t>& bytes, std::uint8_t fill) {
  while (bytes.size() % 4 != 0) bytes.push_back(fill);
}

template <typename T>
std::size_t append(std::vector<std::uint8_t>& bin, const std::vector<T>& values) {
  align4(bin, 0);
  const std::size_t offset = bin.size();
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(values.data());
  bin.insert(bin.end(), bytes, bytes + values.size() * sizeof(T));
  return offset;
}

nlohmann::json vec(vec3 v) { return nlohmann::json::array({v.x, v.y, v.z}); }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) fail("usage: face_model_generator canonical_face_mesh.txt out.glb out.cpp");
  CanonicalFace face = read_canonical_mesh(argv[1]);
  const CanonicalFace canonical = face;
  open_eyes(face);
  close_lips(face);
  cut_opening(face, {kRightEyeLoop.begin(), kRightEyeLoop.end()});
  cut_opening(face, {kLeftEyeLoop.begin(), kLeftEyeLoop.end()});
  std::set<std::uint32_t> mouth_contour(kUpperInnerLip.begin(), kUpperInnerLip.end());
  mouth_contour.insert(kLowerInnerLip.begin(), kLowerInnerLip.end());
  cut_opening(face, mouth_contour);
  const std::set<std::uint32_t> corners{78, 308, 33, 133, 263, 362};
  // The lips' contact pairs coincide, so their boundary curves do too; the mouth and eye corners
  // stay, so the mouth keeps its width and the eyes their shape.
  loop_subdivide(face, corners);
  loop_subdivide(face, corners);

  Mesh skin;
  skin.name = "Skin";
  skin.part = "Skin";
  skin.diffuse = vec3(1);
  skin.specular = vec3(0.12f);
  skin.shininess = 0.15f;
  skin.textured = true;
  for (std::size_t v = 0; v < face.positions.size(); ++v) skin.add(face.positions[v], face.texcoords[v]);
  skin.triangles = face.triangles;
  const std::uint32_t face_vertices = std::uint32_t(skin.positions.size());

  const std::vector<std::uint32_t> oval = boundary_loop(skin.triangles, kForeheadTop);
  const std::vector<std::uint32_t> right_eye = boundary_loop(skin.triangles, 159), left_eye = boundary_loop(skin.triangles, 386);
  const std::vector<std::uint32_t> mouth = boundary_loop(skin.triangles, 13);
  if (oval.size() != 36 * 4 || right_eye.size() != 64 || left_eye.size() != 64 || mouth.size() != 80) {
    fail("unexpected openings: oval " + std::to_string(oval.size()) + ", eyes " + std::to_string(right_eye.size()) + "/" +
         std::to_string(left_eye.size()) + ", mouth " + std::to_string(mouth.size()));
  }

  // Eyeballs: centred behind the lids so that the iris, seen from the front, touches both lids.
  Eyeball eyes[2];
  for (int e = 0; e < 2; ++e) {
    const vec3 upper = skin.positions[e == 0 ? 386 : 159], lower = skin.positions[e == 0 ? 374 : 145];
    Eyeball& eye = eyes[e];
    eye.radius = 1.2f;
    eye.iris_radius = (upper.y - lower.y) / 2;
    const float lid_z = std::max(upper.z, lower.z);
    eye.centre = {upper.x, (upper.y + lower.y) / 2, lid_z - 0.06f - std::sqrt(eye.radius * eye.radius - eye.iris_radius * eye.iris_radius)};
  }
  for (int e = 0; e < 2; ++e) {
    const auto& contour = e == 0 ? left_eye : right_eye;
    std::vector<std::vector<vec3>> rings(2);
    for (auto v : contour) {
      const vec3 p = skin.positions[v], toward = eyes[e].centre - p;
      rings[0].push_back(p + 0.12f * toward);
      rings[1].push_back(p + 0.3f * toward);
    }
    extrude_contour(skin, contour, rings);
  }
  {
    // The lips curl inward, each toward its own side, so they part cleanly. From one corner the
    // loop runs along one lip to the other corner, then back along the other lip.
    std::size_t corner_a = 0, corner_b = 0, middle_upper = 0;
    for (std::size_t i = 0; i < mouth.size(); ++i) {
      if (mouth[i] == 78) corner_a = i;
      if (mouth[i] == 308) corner_b = i;
      if (mouth[i] == 13) middle_upper = i;
    }
    const auto between = [&](std::size_t i) { return corner_a < corner_b ? (i > corner_a && i < corner_b) : (i > corner_a || i < corner_b); };
    std::vector<float> sides(mouth.size(), 0);
    for (std::size_t i = 0; i < mouth.size(); ++i) {
      if (i != corner_a && i != corner_b) sides[i] = between(i) == between(middle_upper) ? 1.0f : -1.0f;
    }
    std::vector<std::vector<vec3>> rings(3);
    for (std::size_t i = 0; i < mouth.size(); ++i) {
      const vec3 p = skin.positions[mouth[i]];
      rings[0].push_back(p + vec3(0, sides[i] * 0.1f, -0.2f));
      rings[1].push_back(p + vec3(0, sides[i] * 0.25f, -0.45f));
      rings[2].push_back(p + vec3(0, sides[i] * 0.35f, -0.8f));
    }
    extrude_contour(skin, mouth, rings);
  }

  // The face's own direction at the oval, continued outward: from the inner neighbours.
  std::vector<vec3> outward;
  {
    std::set<std::uint32_t> on_oval(oval.begin(), oval.end());
    for (std::size_t i = 0; i < oval.size(); ++i) {
      vec3 inner(0);
      int count = 0;
      for (std::size_t t = 0; t < face.triangles.size(); t += 3) {
        for (int k = 0; k < 3; ++k) {
          if (face.triangles[t + std::size_t(k)] != oval[i]) continue;
          for (int l = 0; l < 3; ++l) {
            const auto w = face.triangles[t + std::size_t(l)];
            if (!on_oval.count(w)) inner += skin.positions[w], ++count;
          }
        }
      }
      const vec3 b = skin.positions[oval[i]];
      outward.push_back(count == 0 ? glm::normalize(b - kHeadCentre) : glm::normalize(b - inner / float(count)));
    }
  }
  const Loft loft = loft_back_of_head(skin, oval, outward);
  {
    // Smooth the loft and the face's outermost band into one surface.
    std::vector<std::uint32_t> movable;
    for (std::size_t k = 1; k + 1 < loft.rings.size(); ++k) movable.insert(movable.end(), loft.rings[k].begin(), loft.rings[k].end());
    std::set<std::uint32_t> band(oval.begin(), oval.end());
    for (int step = 0; step < 8; ++step) {
      std::set<std::uint32_t> grown = band;
      for (std::size_t t = 0; t < face.triangles.size(); t += 3) {
        for (int k = 0; k < 3; ++k) {
          if (band.count(face.triangles[t + std::size_t(k)])) grown.insert({face.triangles[t], face.triangles[t + 1], face.triangles[t + 2]});
        }
      }
      band = std::move(grown);
    }
    movable.insert(movable.end(), band.begin(), band.end());
    const std::vector<std::int64_t> partners = mirror_partners(skin, 0.06f);
    smooth(skin, movable, 30);
    symmetrize(skin, partners);
  }
  // Feature point 7.1, the top of the spine, as the centre of a small disc inside the neck.
  const vec3 spine_top{0, -3.2f, -5.3f};
  const std::uint32_t spine = skin.add(spine_top, kPlainSkinUv);
  {
    std::vector<std::uint32_t> rim;
    for (int s = 0; s < 8; ++s) {
      const float a = 2 * kPi * float(s) / 8;
      rim.push_back(skin.add(spine_top + vec3(0.5f * std::cos(a), 0, -0.5f * std::sin(a)), kPlainSkinUv));
    }
    for (int s = 0; s < 8; ++s) skin.triangle(spine, rim[std::size_t(s)], rim[std::size_t((s + 1) % 8)]);
  }
  const Ear left_ear = add_ear(skin, true, kPlainSkinUv);
  const Ear right_ear = add_ear(skin, false, kPlainSkinUv);
  compute_normals(skin);

  // Hair: the loft's cells above the hairline, lifted off the skin; at the edge it sinks under the
  // skin, so the hairline is the smooth curve where the two cross.
  Mesh hair;
  hair.name = "Hair";
  hair.part = "Hair";
  hair.diffuse = {0.2f, 0.13f, 0.08f};
  hair.specular = vec3(0.15f);
  hair.shininess = 0.3f;
  std::optional<std::uint32_t> hair_front_middle;
  std::uint32_t hair_over_crown = 0;
  std::uint32_t skin_crown = 0, skin_back = 0;
  {
    const auto weight = [&](vec3 p) {
      const float hairline = p.z > -3.0f ? 5.0f : 5.0f - 8.8f * smoothstep(-3.0f, -12.5f, p.z) - 1.5f * smoothstep(-3.0f, -6.0f, p.z) * (1 - smoothstep(-6.5f, -9.0f, p.z));
      return smoothstep(hairline - 1.2f, hairline + 1.2f, p.y);
    };
    const std::size_t m = oval.size();
    std::map<std::uint32_t, std::uint32_t> copy;
    const auto lifted = [&](std::uint32_t v) {
      auto it = copy.find(v);
      if (it != copy.end()) return it->second;
      const float w = weight(skin.positions[v]);
      const vec3 out = glm::normalize(skin.positions[v] - kHeadCentre);
      const std::uint32_t h = hair.add(skin.positions[v] + out * (-0.15f + 0.45f * w));
      copy[v] = h;
      return h;
    };
    for (std::size_t k = 1; k < kHeadRings + 3; ++k) {
      for (std::size_t i = 0; i < m; ++i) {
        const std::size_t j = (i + 1) % m;
        const std::uint32_t a = loft.rings[k][j], b = loft.rings[k][i], c = loft.rings[k + 1][i], d = loft.rings[k + 1][j];
        if (weight(skin.positions[a]) > 0 || weight(skin.positions[b]) > 0 || weight(skin.positions[c]) > 0 || weight(skin.positions[d]) > 0) {
          hair.quad(lifted(a), lifted(b), lifted(c), lifted(d));
        }
      }
    }
    hair.texcoords.clear();
    hair.colors.clear();
    compute_normals(hair);
    // The forehead path is the oval's midline vertex: its loft ring points lie on x = 0.
    std::size_t middle_path = 0;
    for (std::size_t i = 0; i < m; ++i) {
      if (oval[i] == kForeheadTop) middle_path = i;
    }
    float top = -1e9f, back = 1e9f;
    for (std::size_t k = 1; k < loft.rings.size(); ++k) {
      const std::uint32_t v = loft.rings[k][middle_path];
      if (skin.positions[v].y > top) top = skin.positions[v].y, skin_crown = v;
      if (skin.positions[v].z < back && skin.positions[v].y > -2.0f) back = skin.positions[v].z, skin_back = v;
      if (copy.count(v) && !hair_front_middle) hair_front_middle = copy.at(v);
    }
    hair_over_crown = copy.at(skin_crown);
  }

  Mesh eyeball_left = make_eyeball("EyeballLeft", "EyeballLeft", eyes[0]);
  Mesh eyeball_right = make_eyeball("EyeballRight", "EyeballRight", eyes[1]);
  const vec3 lips_contact = skin.positions[13];
  const vec3 bite_front = lips_contact - vec3(0, 0, kTeethFrontDepth);
  Teeth upper = make_teeth(true, bite_front, 1.0f);
  Teeth lower = make_teeth(false, bite_front, 0.9f);
  Tongue tongue = make_tongue(bite_front - vec3(0, 0.02f, kToothThickness + 0.05f));
  Mesh cavity = make_mouth_cavity(bite_front);
  for (Mesh* m : {&eyeball_left, &eyeball_right, &upper.mesh, &lower.mesh, &tongue.mesh, &cavity}) compute_normals(*m);

  std::vector<Mesh*> meshes{&skin, &hair, &eyeball_left, &eyeball_right, &upper.mesh, &lower.mesh, &tongue.mesh, &cavity};
  enum : std::uint32_t { kSkin, kHair, kEyeLeft, kEyeRight, kTeethUp, kTeethLow, kTongue, kCavity };

  // ---- The 84 feature points (kFeaturePoints' descriptions), the face's left at +x.
  std::map<std::string, PointRef> points;
  const auto skin_point = [&](const char* label, std::uint32_t v) { points[label] = {kSkin, v}; };
  const auto front = [&](vec3 target) { return nearest(skin, target, 0, face_vertices, true); };
  const vec3 le = eyes[0].centre, re = eyes[1].centre;
  skin_point("2.1", 152);
  skin_point("2.2", 13);
  skin_point("2.3", 14);
  skin_point("2.4", 308);
  skin_point("2.5", 78);
  skin_point("2.6", 311);
  skin_point("2.7", 81);
  skin_point("2.8", 402);
  skin_point("2.9", 178);
  {
    std::uint32_t boss = 0;
    float most = -1e9f;
    for (std::uint32_t v = 0; v < face_vertices; ++v) {
      const vec3 p = skin.positions[v];
      if (std::abs(p.x) < 1e-5f && p.y < -6.5f && p.y > -9.0f && p.z > most) most = p.z, boss = v;
    }
    skin_point("2.10", boss);
  }
  skin_point("2.11", 400);
  skin_point("2.12", 176);
  skin_point("2.13", 397);
  skin_point("2.14", 172);
  skin_point("3.1", 386);
  skin_point("3.2", 159);
  skin_point("3.3", 374);
  skin_point("3.4", 145);
  points["3.5"] = {kEyeLeft, 0};
  points["3.6"] = {kEyeRight, 0};
  skin_point("3.7", 263);
  skin_point("3.8", 133);
  skin_point("3.9", front({le.x, skin.positions[374].y - 0.45f, 0}));
  skin_point("3.10", front({re.x, skin.positions[145].y - 0.45f, 0}));
  skin_point("3.11", 362);
  skin_point("3.12", 33);
  skin_point("3.13", front({le.x, skin.positions[386].y + 0.45f, 0}));
  skin_point("3.14", front({re.x, skin.positions[159].y + 0.45f, 0}));
  skin_point("4.1", 285);
  skin_point("4.2", 55);
  skin_point("4.3", 334);
  skin_point("4.4", 105);
  skin_point("4.5", 276);
  skin_point("4.6", 46);
  skin_point("5.1", 280);
  skin_point("5.2", 50);
  skin_point("5.3", front({5.2f, 0.9f, 0}));
  skin_point("5.4", front({-5.2f, 0.9f, 0}));
  points["6.1"] = {kTongue, tongue.tip};
  points["6.2"] = {kTongue, tongue.body};
  points["6.3"] = {kTongue, tongue.left};
  points["6.4"] = {kTongue, tongue.right};
  skin_point("7.1", spine);
  skin_point("8.1", 0);
  skin_point("8.2", 17);
  skin_point("8.3", 291);
  skin_point("8.4", 61);
  skin_point("8.5", 269);
  skin_point("8.6", 39);
  skin_point("8.7", 405);
  skin_point("8.8", 181);
  skin_point("8.9", 37);
  skin_point("8.10", 267);
  skin_point("9.1", front({1.75f, -1.3f, 0}));
  skin_point("9.2", front({-1.75f, -1.3f, 0}));
  skin_point("9.3", 4);
  skin_point("9.4", 98);
  skin_point("9.5", 327);
  skin_point("9.6", front({-0.85f, 3.0f, 0}));
  skin_point("9.7", front({0.85f, 3.0f, 0}));
  points["9.8"] = {kTeethUp, upper.gum_middle};
  points["9.9"] = {kTeethLow, lower.gum_middle};
  points["9.10"] = {kTeethUp, upper.occlusal_middle};
  points["9.11"] = {kTeethLow, lower.occlusal_middle};
  skin_point("9.12", front({0, 1.0f, 0}));
  skin_point("9.13", front({0.8f, 1.0f, 0}));
  skin_point("9.14", front({-0.8f, 1.0f, 0}));
  skin_point("9.15", 2);
  const int top = kEarSegments / 4, back = 0, bottom = 3 * kEarSegments / 4;
  const int upper_contact = kEarSegments / 2 - kEarSegments / 12, lower_contact = kEarSegments / 2 + kEarSegments / 12;
  skin_point("10.1", left_ear.rim(top));
  skin_point("10.2", right_ear.rim(top));
  skin_point("10.3", left_ear.rim(back));
  skin_point("10.4", right_ear.rim(back));
  skin_point("10.5", left_ear.rim(bottom));
  skin_point("10.6", right_ear.rim(bottom));
  skin_point("10.7", left_ear.rim(lower_contact));
  skin_point("10.8", right_ear.rim(lower_contact));
  skin_point("10.9", left_ear.rim(upper_contact));
  skin_point("10.10", right_ear.rim(upper_contact));
  if (!hair_front_middle) fail("no hair on the forehead's path");
  points["11.1"] = {kHair, *hair_front_middle};
  points["11.2"] = {kHair, nearest(hair, {-4.6f, 9.0f, 2.0f}, 0, std::uint32_t(hair.positions.size()))};
  points["11.3"] = {kHair, nearest(hair, {4.6f, 9.0f, 2.0f}, 0, std::uint32_t(hair.positions.size()))};
  skin_point("11.4", skin_crown);
  points["11.5"] = {kHair, hair_over_crown};
  skin_point("11.6", skin_back);
  if (points.size() != 84) fail("expected 84 feature points, have " + std::to_string(points.size()));

  // ---- To model units, then glTF.
  for (Mesh* m : meshes) {
    for (vec3& p : m->positions) p *= kCentimetresToModel;
  }
  const vec3 jaw_pivot = vec3(0, -0.6f, -2.6f) * kCentimetresToModel;

  std::vector<std::uint8_t> pixels = paint_skin(canonical);
  std::vector<std::uint8_t> png;
  stbi_write_png_to_func(
      [](void* context, void* data, int size) {
        auto* out = static_cast<std::vector<std::uint8_t>*>(context);
        out->insert(out->end(), static_cast<std::uint8_t*>(data), static_cast<std::uint8_t*>(data) + size);
      },
      &png, kTextureSize, kTextureSize, 3, pixels.data(), kTextureSize * 3);
  if (png.empty()) fail("PNG encoding failed");

  using nlohmann::json;
  json gltf;
  gltf["asset"] = {{"version", "2.0"}, {"generator", "m4face face_model_generator"},
                   {"copyright", "Face mesh derived from MediaPipe's canonical face model, Apache-2.0 (see NOTICE)"}};
  std::vector<std::uint8_t> bin;
  json accessors = json::array(), views = json::array(), gltf_meshes = json::array(), nodes = json::array(), materials = json::array();
  const auto view = [&](std::size_t offset, std::size_t length, int target) {
    json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}};
    if (target != 0) v["target"] = target;
    views.push_back(v);
    return views.size() - 1;
  };
  const auto accessor = [&](std::size_t view_index, int component, std::size_t count, const char* type, json min = {}, json max = {}) {
    json a = {{"bufferView", view_index}, {"componentType", component}, {"count", count}, {"type", type}};
    if (!min.is_null()) a["min"] = min, a["max"] = max;
    accessors.push_back(a);
    return accessors.size() - 1;
  };
  json parts = json::array();
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    Mesh& m = *meshes[i];
    vec3 lo(1e30f), hi(-1e30f);
    for (const vec3& p : m.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
    json attributes;
    attributes["POSITION"] = accessor(view(append(bin, m.positions), m.positions.size() * 12, 34962), 5126, m.positions.size(), "VEC3", vec(lo), vec(hi));
    attributes["NORMAL"] = accessor(view(append(bin, m.normals), m.normals.size() * 12, 34962), 5126, m.normals.size(), "VEC3");
    if (!m.texcoords.empty()) {
      std::vector<vec2> flipped;  // glTF's texture origin is the image's top-left
      for (const vec2& t : m.texcoords) flipped.push_back({t.x, 1 - t.y});
      attributes["TEXCOORD_0"] = accessor(view(append(bin, flipped), flipped.size() * 8, 34962), 5126, flipped.size(), "VEC2");
    }
    bool has_colors = false;
    for (const vec3& c : m.colors) has_colors = has_colors || c != vec3(1);
    if (has_colors) attributes["COLOR_0"] = accessor(view(append(bin, m.colors), m.colors.size() * 12, 34962), 5126, m.colors.size(), "VEC3");
    std::size_t indices = 0;
    if (m.positions.size() < 65536) {
      std::vector<std::uint16_t> small(m.triangles.begin(), m.triangles.end());
      indices = accessor(view(append(bin, small), small.size() * 2, 34963), 5123, small.size(), "SCALAR");
    } else {
      indices = accessor(view(append(bin, m.triangles), m.triangles.size() * 4, 34963), 5125, m.triangles.size(), "SCALAR");
    }
    json material = {{"name", m.name},
                     {"pbrMetallicRoughness", {{"baseColorFactor", {m.diffuse.r, m.diffuse.g, m.diffuse.b, 1.0}}, {"metallicFactor", 0.0}, {"roughnessFactor", 1.0 - m.shininess}}},
                     {"extras", {{"m4face", {{"diffuse", vec(m.diffuse)}, {"specular", vec(m.specular)}, {"shininess", m.shininess}, {"transparency", 0.0}}}}}};
    if (m.textured) material["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
    if (m.part == "MouthCavity") material["doubleSided"] = true;
    materials.push_back(material);
    gltf_meshes.push_back({{"name", m.name}, {"primitives", json::array({{{"attributes", attributes}, {"indices", indices}, {"material", i}, {"mode", 4}}})}});
    nodes.push_back({{"name", m.name}, {"mesh", i}});
    parts.push_back(m.part);
  }
  const std::size_t image_view = view(append(bin, png), png.size(), 0);
  align4(bin, 0);
  gltf["buffers"] = json::array({{{"byteLength", bin.size()}}});
  gltf["bufferViews"] = views;
  gltf["accessors"] = accessors;
  gltf["meshes"] = gltf_meshes;
  gltf["nodes"] = nodes;
  json scene_nodes = json::array();
  for (std::size_t i = 0; i < nodes.size(); ++i) scene_nodes.push_back(i);
  gltf["scenes"] = json::array({{{"name", "neutral face"}, {"nodes", scene_nodes}}});
  gltf["scene"] = 0;
  gltf["materials"] = materials;
  gltf["images"] = json::array({{{"name", "skin"}, {"bufferView", image_view}, {"mimeType", "image/png"}}});
  gltf["samplers"] = json::array({{{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 33071}, {"wrapT", 33071}}});
  gltf["textures"] = json::array({{{"sampler", 0}, {"source", 0}}});
  json feature_points = json::object();
  for (const auto& [label, ref] : points) feature_points[label] = {ref.mesh, ref.vertex};
  const auto eyeball_centre = [&](int e) { return vec(eyes[e].centre * kCentimetresToModel); };
  gltf["extras"] = {{"m4face",
                     {{"version", 1},
                      {"name", "m4face default neutral face"},
                      {"parts", parts},
                      {"feature_points", feature_points},
                      {"rig",
                       {{"head_pivot", vec(spine_top * kCentimetresToModel)},
                        {"jaw_pivot", vec(jaw_pivot)},
                        {"eyeball_centre", json::array({eyeball_centre(0), eyeball_centre(1)})},
                        {"eyeball_radius", eyes[0].radius * kCentimetresToModel},
                        {"iris_radius", eyes[0].iris_radius * kCentimetresToModel}}}}}};

  std::string text = gltf.dump();
  while (text.size() % 4 != 0) text.push_back(' ');
  std::vector<std::uint8_t> glb;
  const auto u32 = [&](std::uint32_t x) {
    for (int k = 0; k < 4; ++k) glb.push_back(std::uint8_t(x >> (8 * k)));
  };
  u32(0x46546C67);  // "glTF"
  u32(2);
  u32(std::uint32_t(12 + 8 + text.size() + 8 + bin.size()));
  u32(std::uint32_t(text.size()));
  u32(0x4E4F534A);  // "JSON"
  glb.insert(glb.end(), text.begin(), text.end());
  u32(std::uint32_t(bin.size()));
  u32(0x004E4942);  // "BIN\0"
  glb.insert(glb.end(), bin.begin(), bin.end());

  std::ofstream out_glb(argv[2], std::ios::binary);
  out_glb.write(reinterpret_cast<const char*>(glb.data()), std::streamsize(glb.size()));
  if (!out_glb) fail(std::string("cannot write ") + argv[2]);
  std::ofstream out_cpp(argv[3]);
  out_cpp << "// Generated by visual/assets/face_model_generator.cpp: default_face.glb's bytes.\n"
             "#include <cstddef>\n#include <cstdint>\n\nnamespace m4f::visual::face::detail {\n"
             "extern const std::uint8_t kDefaultFaceGlb[];\nextern const std::size_t kDefaultFaceGlbSize;\n"
             "alignas(4) const std::uint8_t kDefaultFaceGlb[] =\n";
  static const char* hex = "0123456789abcdef";
  for (std::size_t i = 0; i < glb.size(); i += 2048) {
    out_cpp << "    \"";
    for (std::size_t k = i; k < std::min(glb.size(), i + 2048); ++k) out_cpp << "\\x" << hex[glb[k] >> 4] << hex[glb[k] & 15];
    out_cpp << "\"\n";
  }
  out_cpp << ";\nconst std::size_t kDefaultFaceGlbSize = " << glb.size() << ";\n}  // namespace m4f::visual::face::detail\n";
  if (!out_cpp) fail(std::string("cannot write ") + argv[3]);
  std::size_t total = 0;
  for (Mesh* m : meshes) total += m->positions.size();
  std::cout << "face_model_generator: " << total << " vertices, " << glb.size() << " bytes\n";
  return 0;
}
