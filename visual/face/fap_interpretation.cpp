#include "visual/face/fap_interpretation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

namespace m4f::visual::face {

namespace {

using systems::Errc;
using systems::make_error;

constexpr float kInfinity = std::numeric_limits<float>::infinity();
constexpr float kPi = 3.14159265358979f;
// The share of the chin's backward swing the jaw's forward glide takes back.
constexpr float kCondyleGlide = 0.8f;

// Raised cosine: 1 at 0, 0 from 1 on, with zero slope at both ends.
float falloff(float u) { return u >= 1 ? 0.0f : u <= 0 ? 1.0f : 0.5f * (1 + std::cos(kPi * u)); }

float smoothstep(float edge0, float edge1, float x) {
  const float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
  return t * t * (3 - 2 * t);
}

glm::vec3 motion_direction(Motion motion) {
  switch (motion) {
    case Motion::Up: return {0, 1, 0};
    case Motion::Down: return {0, -1, 0};
    case Motion::Left: return {1, 0, 0};  // the face's left is +x (fap-semantics.md §9)
    case Motion::Right: return {-1, 0, 0};
    case Motion::Forward: return {0, 0, 1};
    default: return {0, 0, 0};
  }
}

int point_index(FeaturePointId id) { return int(*feature_point_index(id)); }

glm::mat3 rotation_x(float angle) {
  const float c = std::cos(angle), s = std::sin(angle);
  return glm::mat3(1, 0, 0, 0, c, s, 0, -s, c);  // columns; y' = c·y − s·z, z' = s·y + c·z
}
glm::mat3 rotation_y(float angle) {
  const float c = std::cos(angle), s = std::sin(angle);
  return glm::mat3(c, 0, -s, 0, 1, 0, s, 0, c);  // x' = c·x + s·z: +angle turns +z toward +x
}
glm::mat3 rotation_z(float angle) {
  const float c = std::cos(angle), s = std::sin(angle);
  return glm::mat3(c, s, 0, -s, c, 0, 0, 0, 1);  // x' = c·x − s·y: +angle tips +y toward −x
}

// The turn about the x axis through `centre` that moves `point` vertically by `drop` (down
// positive): the point sits at angle α in the y–z plane, and y' = r·sin(α − θ).
float turn_for_drop(glm::vec3 point, glm::vec3 centre, float drop, float limit) {
  const float y = point.y - centre.y, z = point.z - centre.z;
  const float r = std::hypot(y, z);
  if (r <= 0) return 0;
  const float alpha = std::atan2(y, z);
  const float theta = alpha - std::asin(std::clamp((y - drop) / r, -1.0f, 1.0f));
  return std::clamp(theta, -limit, limit);
}

// Piecewise-linear interpolation over samples sorted by x, clamped at the ends.
float interpolate(const std::vector<std::pair<float, float>>& samples, float x) {
  if (samples.empty()) return 0;
  if (x <= samples.front().first) return samples.front().second;
  if (x >= samples.back().first) return samples.back().second;
  const auto upper = std::lower_bound(samples.begin(), samples.end(), x,
                                      [](const auto& sample, float at) { return sample.first < at; });
  const auto lower = upper - 1;
  const float span = upper->first - lower->first;
  const float t = span > 0 ? (x - lower->first) / span : 0;
  return lower->second + t * (upper->second - lower->second);
}

// Cubic Hermite through five points with finite-difference tangents, clamped outside.
glm::vec3 hermite(const std::array<float, 5>& xs, const std::array<glm::vec3, 5>& ys, float x) {
  if (x <= xs[0]) return ys[0];
  if (x >= xs[4]) return ys[4];
  std::size_t i = 0;
  while (i < 3 && x > xs[i + 1]) ++i;
  auto tangent = [&](std::size_t k) {
    if (k == 0) return (ys[1] - ys[0]) / (xs[1] - xs[0]);
    if (k == 4) return (ys[4] - ys[3]) / (xs[4] - xs[3]);
    return (ys[k + 1] - ys[k - 1]) / (xs[k + 1] - xs[k - 1]);
  };
  const float h = xs[i + 1] - xs[i];
  const float t = (x - xs[i]) / h, t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * ys[i] + (t3 - 2 * t2 + t) * h * tangent(i) + (-2 * t3 + 3 * t2) * ys[i + 1] +
         (t3 - t2) * h * tangent(i + 1);
}

struct RimHalves {
  std::vector<std::uint32_t> first, second;  // the half nearest `first`, the other half
};

// The rim vertex nearest to `vertex` along the surface, within `reach`.
std::optional<std::uint32_t> nearest_rim_vertex(const MeshTopology& topology, std::uint32_t vertex, float reach) {
  const auto distance = topology.surface_distance(std::array{vertex}, reach);
  std::optional<std::uint32_t> nearest;
  for (std::uint32_t v = 0; v < distance.size(); ++v) {
    if (topology.on_rim(v) && std::isfinite(distance[v]) && (!nearest || distance[v] < distance[*nearest])) nearest = v;
  }
  return nearest;
}

// The opening nearest to the feature points `first` and `second` (which may sit on its rim or on
// the lips or lids around it), split at the rim vertices nearest to the two corners into the
// half nearest `first` and the other, each with both corners.
systems::Result<RimHalves> split_rim(const MeshTopology& topology, std::uint32_t first, std::uint32_t second,
                                      std::uint32_t corner_a, std::uint32_t corner_b, float reach, std::string_view what) {
  const auto rim_first = nearest_rim_vertex(topology, first, reach), rim_second = nearest_rim_vertex(topology, second, reach);
  const auto rim_a = nearest_rim_vertex(topology, corner_a, reach), rim_b = nearest_rim_vertex(topology, corner_b, reach);
  const auto no_opening = [&] {
    return make_error(Errc::Invalid, fmt::format("the face model's skin has no {} opening near its feature points", what));
  };
  if (!rim_first || !rim_second || !rim_a || !rim_b) return no_opening();
  const auto loop = topology.boundary_loop(*rim_first);
  auto find = [&](std::uint32_t vertex) -> std::optional<std::size_t> {
    for (std::size_t k = 0; k < loop.size(); ++k) {
      if (loop[k] == vertex) return k;
    }
    return std::nullopt;
  };
  const auto a = find(*rim_a), b = find(*rim_b), at_first = find(*rim_first), at_second = find(*rim_second);
  if (!a || !b || !at_first || !at_second || *a == *b) return no_opening();
  // Walking from corner a to corner b either passes the first point's rim vertex or not.
  std::vector<std::uint32_t> forward, backward;
  for (std::size_t k = *a;; k = (k + 1) % loop.size()) {
    forward.push_back(loop[k]);
    if (k == *b) break;
  }
  for (std::size_t k = *b;; k = (k + 1) % loop.size()) {
    backward.push_back(loop[k]);
    if (k == *a) break;
  }
  auto holds = [&](const std::vector<std::uint32_t>& half, std::size_t at) {
    return std::find(half.begin(), half.end(), loop[at]) != half.end();
  };
  if (holds(forward, *at_first) && holds(backward, *at_second)) return RimHalves{std::move(forward), std::move(backward)};
  if (holds(backward, *at_first) && holds(forward, *at_second)) return RimHalves{std::move(backward), std::move(forward)};
  return make_error(Errc::Invalid, fmt::format("the face model's {} opening does not separate its two sides", what));
}

// 1 on the first side of an opening, 0 on the second, 0.5 where both rims are as far (the
// corners): by how much nearer along the surface one rim is, over `scale`.
float side_share(float to_first, float to_second, float scale) {
  if (!std::isfinite(to_first)) return std::isfinite(to_second) ? 0.0f : 0.5f;
  if (!std::isfinite(to_second)) return 1.0f;
  return smoothstep(-scale, scale, to_second - to_first);
}

bool deformable(FacePart part) {
  return part == FacePart::Skin || part == FacePart::Tongue || part == FacePart::MouthCavity;
}

// The FAPs whose feature points lie on the lip contours (fap-semantics.md §3, groups 2 and 8).
bool is_lip_fap(int fap) { return (fap >= 4 && fap <= 13) || fap == 16 || fap == 17 || (fap >= 51 && fap <= 60); }

}  // namespace

systems::Result<FapInterpretation> FapInterpretation::create(const FaceModel& model) {
  FapInterpretation built;
  built.model_ = &model;
  auto fapu = compute_fapu(model.feature_point_set());
  if (!fapu) return std::move(fapu).error();
  built.fapu_ = fapu->fapu;
  const float es0 = float(built.fapu_.es * kFapuDivisor), mw0 = float(built.fapu_.mw * kFapuDivisor);

  for (const FaceMesh& mesh : model.meshes) built.topology_.emplace_back(mesh.positions, mesh.triangles);
  for (const FaceMesh& mesh : model.meshes) built.recompute_normals_.push_back(deformable(mesh.part));
  built.jaw_weight_.resize(model.meshes.size());
  built.head_weight_.resize(model.meshes.size());

  auto ref = [&](FeaturePointId id) { return model.feature_points[point_index(id)]; };
  auto at = [&](FeaturePointId id) { return model.feature_point(id); };
  const VertexRef mid_upper = ref({2, 2});
  built.skin_ = mid_upper.mesh;
  const FaceMesh& skin = model.meshes[built.skin_];
  if (skin.part != FacePart::Skin) return make_error(Errc::Invalid, "feature point 2.2 of the face model is not on its skin");
  const MeshTopology& skin_topology = built.topology_[built.skin_];
  for (FeaturePointId id : {FeaturePointId{2, 3}, FeaturePointId{2, 4}, FeaturePointId{2, 5}, FeaturePointId{3, 1},
                            FeaturePointId{3, 2}, FeaturePointId{3, 3}, FeaturePointId{3, 4}}) {
    if (ref(id).mesh != built.skin_) {
      return make_error(Errc::Invalid, fmt::format("feature point {} of the face model is not on its skin", id.label()));
    }
  }

  // --- Lips -------------------------------------------------------------------------------
  auto mouth = split_rim(skin_topology, mid_upper.vertex, ref({2, 3}).vertex, ref({2, 4}).vertex, ref({2, 5}).vertex,
                         0.5f * mw0, "mouth");
  if (!mouth) return std::move(mouth).error();
  const auto to_upper = skin_topology.surface_distance(mouth->first, kInfinity);
  const auto to_lower = skin_topology.surface_distance(mouth->second, kInfinity);
  static constexpr std::array<std::array<FeaturePointId, 5>, 4> kLipCurves{{
      {{{2, 5}, {2, 7}, {2, 2}, {2, 6}, {2, 4}}},
      {{{2, 5}, {2, 9}, {2, 3}, {2, 8}, {2, 4}}},
      {{{8, 4}, {8, 6}, {8, 1}, {8, 5}, {8, 3}}},
      {{{8, 4}, {8, 8}, {8, 2}, {8, 7}, {8, 3}}},
  }};
  for (std::size_t c = 0; c < 4; ++c) {
    for (std::size_t k = 0; k < 5; ++k) {
      built.lip_curves_[c].point[k] = point_index(kLipCurves[c][k]);
      built.lip_curves_[c].x[k] = at(kLipCurves[c][k]).x;
      if (ref(kLipCurves[c][k]).mesh != built.skin_) {
        return make_error(Errc::Invalid, fmt::format("feature point {} of the face model is not on its skin", kLipCurves[c][k].label()));
      }
      if (k > 0 && !(built.lip_curves_[c].x[k] > built.lip_curves_[c].x[k - 1])) {
        return make_error(Errc::Invalid, "the face model's lip feature points are not in order from its right to its left");
      }
    }
  }
  // How far each contour lies from the mouth opening along the surface, at its points' x.
  auto depth = [&](const LipCurve& curve, const std::vector<float>& to_opening) {
    std::vector<std::pair<float, float>> samples;
    for (std::size_t k = 0; k < 5; ++k) {
      const float d = to_opening[model.feature_points[curve.point[k]].vertex];
      samples.push_back({curve.x[k], std::isfinite(d) ? d : 0.0f});
    }
    return samples;
  };
  const auto upper_inner = depth(built.lip_curves_[0], to_upper), lower_inner = depth(built.lip_curves_[1], to_lower);
  const auto upper_outer = depth(built.lip_curves_[2], to_upper), lower_outer = depth(built.lip_curves_[3], to_lower);
  const float upper_thickness = upper_outer[2].second - upper_inner[2].second;
  const float lower_thickness = lower_outer[2].second - lower_inner[2].second;
  if (!(upper_thickness > 0) || !(lower_thickness > 0)) {
    return make_error(Errc::Invalid, "the face model's outer lip points are not outside its inner lip points");
  }
  const float lip_skin = 0.3f * mw0;  // how far lip motion reaches into the skin around the lips
  std::vector<float> upper_share(skin.positions.size());
  for (std::uint32_t v = 0; v < skin.positions.size(); ++v) {
    upper_share[v] = side_share(to_upper[v], to_lower[v], 0.15f * mw0);
    const float x = skin.positions[v].x;
    // 0 up to the inner contour (the lip's inside goes with it), 1 at the outer contour.
    auto place = [&](float to_opening, const std::vector<std::pair<float, float>>& inner,
                     const std::vector<std::pair<float, float>>& outer, float thickness, float& contour, float& follow) {
      const float from = interpolate(inner, x);
      const float to = std::max(interpolate(outer, x), from + 0.25f * thickness);
      contour = std::clamp((to_opening - from) / (to - from), 0.0f, 1.0f);
      follow = to_opening <= to ? 1.0f : falloff((to_opening - to) / lip_skin);
    };
    LipVertex lip{v, x, upper_share[v], 0, 0, 0, 0};
    place(to_upper[v], upper_inner, upper_outer, upper_thickness, lip.contour_upper, lip.follow_upper);
    place(to_lower[v], lower_inner, lower_outer, lower_thickness, lip.contour_lower, lip.follow_lower);
    if (lip.upper * lip.follow_upper + (1 - lip.upper) * lip.follow_lower > 0) built.lips_.push_back(lip);
  }

  // --- Fields around single feature points -----------------------------------------------------
  struct FieldSpec {
    int fap;
    float radius;  // model units; 0: up to the nearest other point of its set
    int set;       // fields normalised together (0: none)
    bool lower_face_only;
  };
  const float brow_span = glm::distance(at({4, 1}), at({4, 2}));
  const float ear_size = std::max(glm::distance(at({10, 1}), at({10, 5})), glm::distance(at({10, 2}), at({10, 6})));
  const float tongue_length = glm::distance(at({6, 1}), at({6, 2}));
  // A brow's fields leave the eyes' openings and the nose between them: near the rims the skin
  // stays, so a frown does not fold the eyelids. brow_height is the nearest a brow point lies.
  std::vector<std::uint32_t> eye_rims;
  for (FeaturePointId lid : {FeaturePointId{3, 1}, FeaturePointId{3, 2}}) {
    if (const auto rim = nearest_rim_vertex(skin_topology, ref(lid).vertex, 0.3f * es0)) {
      const auto loop = skin_topology.boundary_loop(*rim);
      eye_rims.insert(eye_rims.end(), loop.begin(), loop.end());
    }
  }
  const auto to_eyes = skin_topology.surface_distance(eye_rims, kInfinity);
  float brow_height = kInfinity;
  for (FeaturePointId brow : {FeaturePointId{4, 1}, FeaturePointId{4, 2}, FeaturePointId{4, 3}, FeaturePointId{4, 4},
                              FeaturePointId{4, 5}, FeaturePointId{4, 6}}) {
    brow_height = std::min(brow_height, to_eyes[ref(brow).vertex]);
  }
  if (!std::isfinite(brow_height) || !(brow_height > 0)) {
    return make_error(Errc::Invalid, "the face model's brows are not above eye openings on its skin");
  }
  const std::vector<FieldSpec> specs{
      {18, 0.35f * mw0, 0, true},
      {31, 0, 1, false}, {33, 0, 1, false}, {35, 0, 1, false},
      {32, 0, 2, false}, {34, 0, 2, false}, {36, 0, 2, false},
      {37, 0.5f * brow_span, 0, false}, {38, 0.5f * brow_span, 0, false},
      {39, 0.45f * es0, 0, false}, {40, 0.45f * es0, 0, false},
      {41, 0.35f * es0, 0, false}, {42, 0.35f * es0, 0, false},
      {43, 1.3f * tongue_length, 0, false}, {44, 1.3f * tongue_length, 0, false},
      {45, 1.3f * tongue_length, 0, false}, {46, 1.3f * tongue_length, 0, false},
      {61, 0.12f * es0, 0, false}, {62, 0.12f * es0, 0, false},
      {63, 0.3f * es0, 0, false}, {64, 0.3f * es0, 0, false},
      {65, 1.1f * ear_size, 0, false}, {66, 1.1f * ear_size, 0, false},
      {67, 1.1f * ear_size, 0, false}, {68, 1.1f * ear_size, 0, false},
  };
  for (std::size_t s = 0; s < specs.size(); ++s) {
    const FapInfo& info = *fap_info(specs[s].fap);
    const VertexRef point = model.feature_points[point_index(info.point)];
    float radius = specs[s].radius;
    if (radius == 0) {
      radius = kInfinity;
      for (const FieldSpec& other : specs) {
        if (other.set != specs[s].set || other.fap == specs[s].fap) continue;
        const VertexRef neighbour = model.feature_points[point_index(fap_info(other.fap)->point)];
        if (neighbour.mesh == point.mesh) {
          const float d = built.topology_[point.mesh].surface_distance(std::array{point.vertex}, kInfinity)[neighbour.vertex];
          radius = std::min(radius, d);
        }
      }
      // Overlapping their neighbours, so that the brow lifts as one (the sets are mixed below).
      radius = std::isfinite(radius) ? 1.5f * radius : 0.3f * es0;
    }
    if (!(radius > 0)) {
      return make_error(Errc::Invalid, fmt::format("the face model's feature points of FAP {} coincide", specs[s].fap));
    }
    const auto distance = built.topology_[point.mesh].surface_distance(std::array{point.vertex}, radius);
    FieldFap field{specs[s].fap, point.mesh, motion_direction(info.positive) * float(built.fapu_.of(info.unit)), {}};
    for (std::uint32_t v = 0; v < distance.size(); ++v) {
      float weight = falloff(distance[v] / radius);
      if (specs[s].lower_face_only && point.mesh == built.skin_) weight *= 1 - upper_share[v];
      if (specs[s].set != 0 && point.mesh == built.skin_) weight *= smoothstep(0.2f * brow_height, 0.9f * brow_height, to_eyes[v]);
      if (weight > 1e-4f) field.vertices.push_back({v, weight});
    }
    built.fields_.push_back(std::move(field));
  }
  // The fields of one set overlap (so the brow moves as one between its points) and are mixed so
  // that each point still moves by exactly its FAP: the amounts solve weights × amounts = values
  // at the set's points, an interpolation with the fields as kernels.
  for (int set : {1, 2}) {
    FieldSet mixed;
    for (std::size_t s = 0; s < specs.size(); ++s) {
      if (specs[s].set == set) mixed.fields.push_back(s);
    }
    const std::size_t k = mixed.fields.size();
    std::vector<double> matrix(k * k), inverse(k * k, 0.0);
    for (std::size_t i = 0; i < k; ++i) {
      const VertexRef point = model.feature_points[point_index(fap_info(built.fields_[mixed.fields[i]].fap)->point)];
      for (std::size_t j = 0; j < k; ++j) {
        const FieldFap& field = built.fields_[mixed.fields[j]];
        for (const Weighted& w : field.vertices) {
          if (w.vertex == point.vertex && field.mesh == point.mesh) matrix[i * k + j] = w.weight;
        }
      }
      inverse[i * k + i] = 1;
    }
    // Gauss-Jordan with partial pivoting; the kernels are 1 on their own point, so it is well posed.
    for (std::size_t c = 0; c < k; ++c) {
      std::size_t pivot = c;
      for (std::size_t r = c + 1; r < k; ++r) {
        if (std::abs(matrix[r * k + c]) > std::abs(matrix[pivot * k + c])) pivot = r;
      }
      if (std::abs(matrix[pivot * k + c]) < 1e-6) return make_error(Errc::Invalid, "the face model's brow points coincide");
      for (std::size_t j = 0; j < k; ++j) {
        std::swap(matrix[c * k + j], matrix[pivot * k + j]);
        std::swap(inverse[c * k + j], inverse[pivot * k + j]);
      }
      const double scale = matrix[c * k + c];
      for (std::size_t j = 0; j < k; ++j) {
        matrix[c * k + j] /= scale;
        inverse[c * k + j] /= scale;
      }
      for (std::size_t r = 0; r < k; ++r) {
        if (r == c) continue;
        const double factor = matrix[r * k + c];
        for (std::size_t j = 0; j < k; ++j) {
          matrix[r * k + j] -= factor * matrix[c * k + j];
          inverse[r * k + j] -= factor * inverse[c * k + j];
        }
      }
    }
    mixed.inverse.assign(inverse.begin(), inverse.end());
    built.field_sets_.push_back(std::move(mixed));
  }

  // --- Eyelids --------------------------------------------------------------------------------
  struct EyeSpec {
    FeaturePointId upper, lower, outer, inner, brow;
    int close_upper, close_lower;
  };
  static constexpr std::array<EyeSpec, 2> kEyes{{
      {{3, 1}, {3, 3}, {3, 7}, {3, 11}, {4, 3}, 19, 21},
      {{3, 2}, {3, 4}, {3, 12}, {3, 8}, {4, 4}, 20, 22},
  }};
  for (int e = 0; e < 2; ++e) {
    const EyeSpec& eye = kEyes[std::size_t(e)];
    for (FeaturePointId corner : {eye.outer, eye.inner}) {
      if (ref(corner).mesh != built.skin_) {
        return make_error(Errc::Invalid, fmt::format("feature point {} of the face model is not on its skin", corner.label()));
      }
    }
    auto rim = split_rim(skin_topology, ref(eye.upper).vertex, ref(eye.lower).vertex, ref(eye.outer).vertex,
                         ref(eye.inner).vertex, 0.3f * es0, e == 0 ? "left eye" : "right eye");
    if (!rim) return std::move(rim).error();
    const glm::vec3 centre = model.rig.eyeball_centre[std::size_t(e)];
    auto elevation = [&](glm::vec3 p) { return std::atan2(p.y - centre.y, p.z - centre.z); };
    auto profile = [&](const std::vector<std::uint32_t>& half) {
      std::vector<std::pair<float, float>> samples;
      for (std::uint32_t v : half) samples.push_back({skin.positions[v].x, elevation(skin.positions[v])});
      std::sort(samples.begin(), samples.end());
      return samples;
    };
    const auto upper_rim = profile(rim->first), lower_rim = profile(rim->second);
    const float x_min = upper_rim.front().first, x_max = upper_rim.back().first;
    auto gap = [&](float x) {
      x = std::clamp(x, x_min, x_max);
      return std::max(0.0f, interpolate(upper_rim, x) - interpolate(lower_rim, x));
    };
    const auto to_upper_lid = skin_topology.surface_distance(rim->first, kInfinity);
    const auto to_lower_lid = skin_topology.surface_distance(rim->second, kInfinity);
    const float lid_reach = 0.6f * std::abs(at(eye.brow).y - at(eye.upper).y);
    for (int lid = 0; lid < 2; ++lid) {
      const FeaturePointId centre_id = lid == 0 ? eye.upper : eye.lower;
      const float middle_gap = gap(at(centre_id).x);
      if (!(middle_gap > 0) || !(lid_reach > 0)) {
        return make_error(Errc::Invalid, fmt::format("the face model's {} eye is closed", e == 0 ? "left" : "right"));
      }
      Eyelid eyelid{lid == 0 ? eye.close_upper : eye.close_lower, e, at(centre_id), lid == 0 ? 1.0f : -1.0f, {}};
      const float reach = lid == 0 ? lid_reach : 0.7f * lid_reach;
      const auto& own = lid == 0 ? to_upper_lid : to_lower_lid;
      const auto& other = lid == 0 ? to_lower_lid : to_upper_lid;
      // The lid's margin, from the opening to its feature point, turns whole; the skin above fades.
      const float margin = own[ref(centre_id).vertex];
      for (std::uint32_t v = 0; v < skin.positions.size(); ++v) {
        if (!(own[v] < margin + reach)) continue;
        const float share = falloff(std::max(0.0f, own[v] - margin) / reach) * side_share(own[v], other[v], 0.1f * es0) *
                            gap(skin.positions[v].x) / middle_gap;
        if (share > 1e-4f) eyelid.vertices.push_back({v, share});
      }
      built.eyelids_.push_back(std::move(eyelid));
    }
  }

  // --- Eyeballs -------------------------------------------------------------------------------
  for (int e = 0; e < 2; ++e) {
    const VertexRef pupil = ref(e == 0 ? FeaturePointId{3, 5} : FeaturePointId{3, 6});
    const FacePart expected = e == 0 ? FacePart::EyeballLeft : FacePart::EyeballRight;
    if (model.meshes[pupil.mesh].part != expected) {
      return make_error(Errc::Invalid, fmt::format("feature point 3.{} of the face model is not on its eyeball", 5 + e));
    }
    Eye& eye = built.eyes_[std::size_t(e)];
    eye.mesh = pupil.mesh;
    const glm::vec3 centre = model.rig.eyeball_centre[std::size_t(e)];
    const glm::vec3 axis = glm::normalize(model.meshes[pupil.mesh].positions[pupil.vertex] - centre);
    const auto& positions = model.meshes[pupil.mesh].positions;
    for (std::uint32_t v = 0; v < positions.size(); ++v) {
      const glm::vec3 offset = positions[v] - centre;
      const float along = glm::dot(offset, axis);
      if (along > 0 && glm::length(offset - along * axis) < model.rig.iris_radius * 1.001f) eye.iris.push_back(v);
    }
  }
  if (!(model.rig.iris_radius > 0)) return make_error(Errc::Invalid, "the face model's iris has no size");

  // --- Jaw, tongue, head ----------------------------------------------------------------------
  const glm::vec3 chin = at({2, 1});
  const float jaw_span = std::max(glm::distance(chin, at({2, 13})), glm::distance(chin, at({2, 14})));
  const auto to_chin = skin_topology.surface_distance(std::array{ref({2, 1}).vertex, ref({2, 10}).vertex}, kInfinity);
  float skin_bottom = kInfinity;
  for (const glm::vec3& p : skin.positions) skin_bottom = std::min(skin_bottom, p.y);
  const float lip_line = at({2, 2}).y;
  for (std::uint32_t m = 0; m < model.meshes.size(); ++m) {
    const FaceMesh& mesh = model.meshes[m];
    auto& jaw = built.jaw_weight_[m];
    switch (mesh.part) {
      case FacePart::TeethLower:
      case FacePart::Tongue: jaw.assign(mesh.positions.size(), 1.0f); break;
      case FacePart::MouthCavity:
        for (const glm::vec3& p : mesh.positions) jaw.push_back(1 - smoothstep(lip_line - 0.1f * mw0, lip_line + 0.1f * mw0, p.y));
        break;
      default: break;
    }
    if (m == built.skin_) {
      jaw.resize(mesh.positions.size());
      auto& head = built.head_weight_[m];
      head.resize(mesh.positions.size());
      for (std::uint32_t v = 0; v < mesh.positions.size(); ++v) {
        const float y = mesh.positions[v].y;
        const float reach = to_chin[v] <= 0.55f * jaw_span ? 1.0f : falloff((to_chin[v] - 0.55f * jaw_span) / (0.7f * jaw_span));
        jaw[v] = (1 - upper_share[v]) * reach * smoothstep(chin.y - 0.5f * es0, chin.y, y);
        head[v] = smoothstep(skin_bottom + 0.15f * (chin.y - skin_bottom), chin.y, y);
      }
    } else if (mesh.part == FacePart::Skin) {
      // Ears or other skin pieces apart from the face go with the head.
      built.head_weight_[m].clear();
    }
  }
  const VertexRef tip = ref({6, 1});
  if (model.meshes[tip.mesh].part == FacePart::Tongue) {
    built.tongue_ = tip.mesh;
    built.tongue_axis_point_ = at({6, 2});
    const float half_width = 0.5f * std::abs(at({6, 3}).x - at({6, 4}).x);
    if (!(half_width > 0)) return make_error(Errc::Invalid, "the face model's tongue has no width");
    for (const glm::vec3& p : model.meshes[tip.mesh].positions) {
      built.tongue_side_.push_back(std::clamp((p.x - built.tongue_axis_point_.x) / half_width, -1.0f, 1.0f));
    }
  }
  return built;
}

glm::vec3 FapInterpretation::lip_point_motion(int point_index, const FapValues& values) const {
  glm::vec3 motion(0);
  for (int fap = kFirstLowLevelFap; fap <= kFapCount; ++fap) {
    const FapInfo& info = *fap_info(fap);
    if (!is_lip_fap(fap) || values[std::size_t(fap)] == 0 || int(*feature_point_index(info.point)) != point_index) continue;
    motion += motion_direction(info.positive) * float(values[std::size_t(fap)] * fapu_.of(info.unit));
  }
  return motion;
}

glm::mat3 FapInterpretation::head_rotation(const FapValues& values, const FapuValues& fapu) {
  const auto au = float(fapu.au);
  return rotation_y(values[49] * au) * rotation_x(values[48] * au) * rotation_z(values[50] * au);
}

void FapInterpretation::deform(const FapValues& values, DeformedFace& out) const {
  const FaceModel& model = *model_;
  out.meshes.resize(model.meshes.size());
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    out.meshes[m].positions.assign(model.meshes[m].positions.begin(), model.meshes[m].positions.end());
    out.meshes[m].normals.assign(model.meshes[m].normals.begin(), model.meshes[m].normals.end());
  }
  auto value = [&](int fap) { return values[std::size_t(fap)]; };
  // Only meshes something moved get new normals, so zero FAPs give exactly the neutral face.
  std::vector<bool> moved(model.meshes.size(), false);

  // Lips: each contour's curve through its points' motions.
  std::array<std::array<glm::vec3, 5>, 4> curve_motion{};
  bool lips_move = false;
  for (std::size_t c = 0; c < 4; ++c) {
    for (std::size_t k = 0; k < 5; ++k) {
      curve_motion[c][k] = lip_point_motion(lip_curves_[c].point[k], values);
      lips_move = lips_move || curve_motion[c][k] != glm::vec3(0);
    }
  }
  auto& skin = out.meshes[skin_].positions;
  if (lips_move) {
    for (const LipVertex& lip : lips_) {
      const glm::vec3 upper = glm::mix(hermite(lip_curves_[0].x, curve_motion[0], lip.x),
                                       hermite(lip_curves_[2].x, curve_motion[2], lip.x), lip.contour_upper);
      const glm::vec3 lower = glm::mix(hermite(lip_curves_[1].x, curve_motion[1], lip.x),
                                       hermite(lip_curves_[3].x, curve_motion[3], lip.x), lip.contour_lower);
      skin[lip.vertex] += lip.upper * lip.follow_upper * upper + (1 - lip.upper) * lip.follow_lower * lower;
    }
    moved[skin_] = true;
  }

  std::vector<float> amounts(fields_.size());
  for (std::size_t f = 0; f < fields_.size(); ++f) amounts[f] = value(fields_[f].fap);
  for (const FieldSet& set : field_sets_) {
    const std::size_t k = set.fields.size();
    for (std::size_t i = 0; i < k; ++i) {
      float mixed = 0;
      for (std::size_t j = 0; j < k; ++j) mixed += set.inverse[i * k + j] * value(fields_[set.fields[j]].fap);
      amounts[set.fields[i]] = mixed;
    }
  }
  for (std::size_t f = 0; f < fields_.size(); ++f) {
    const FieldFap& field = fields_[f];
    const float amount = amounts[f];
    if (amount == 0) continue;
    auto& positions = out.meshes[field.mesh].positions;
    const glm::vec3 step = field.direction * amount;
    for (const Weighted& w : field.vertices) positions[w.vertex] += w.weight * step;
    moved[field.mesh] = true;
  }

  // Eyelids slide over the sphere around the eyeball centre.
  for (const Eyelid& lid : eyelids_) {
    const float amount = value(lid.fap);
    if (amount == 0) continue;
    const glm::vec3 centre = model.rig.eyeball_centre[std::size_t(lid.eye)];
    const float turn = turn_for_drop(lid.centre_point, centre, lid.sign * amount * float(fapu_.irisd), 1.4f);
    for (const EyelidVertex& v : lid.vertices) {
      skin[v.vertex] = centre + rotation_x(turn * v.share) * (skin[v.vertex] - centre);
    }
    moved[skin_] = true;
  }

  // Tongue roll lifts both sides about the tongue's middle line.
  if (tongue_ != UINT32_MAX && value(47) != 0) {
    const float turn = value(47) * float(fapu_.au);
    auto& positions = out.meshes[tongue_].positions;
    for (std::size_t v = 0; v < positions.size(); ++v) {
      positions[v] = tongue_axis_point_ + rotation_z(turn * tongue_side_[v]) * (positions[v] - tongue_axis_point_);
    }
    moved[tongue_] = true;
  }

  // Jaw: the chin drops by exactly open_jaw, thrust and shift move it.
  const glm::vec3 pivot = model.rig.jaw_pivot;
  const float open = value(3) == 0 ? 0.0f
                                   : turn_for_drop(model.feature_point({2, 1}), pivot, value(3) * float(fapu_.mns), 0.8f);
  glm::vec3 jaw_shift = glm::vec3(0, 0, value(14) * float(fapu_.mns)) + glm::vec3(-value(15) * float(fapu_.mw), 0, 0);
  if (open != 0) {
    // The condyles glide forward as the jaw opens, so the chin drops more than it swings back.
    const glm::vec3 chin = model.feature_point({2, 1});
    jaw_shift.z -= kCondyleGlide * ((pivot + rotation_x(open) * (chin - pivot)).z - chin.z);
  }
  if (open != 0 || jaw_shift != glm::vec3(0)) {
    const glm::mat3 full = rotation_x(open);
    for (std::size_t m = 0; m < model.meshes.size(); ++m) {
      const auto& weights = jaw_weight_[m];
      if (weights.empty()) continue;
      moved[m] = true;
      auto& positions = out.meshes[m].positions;
      auto& normals = out.meshes[m].normals;
      for (std::size_t v = 0; v < positions.size(); ++v) {
        const float w = weights[v];
        if (w <= 0) continue;
        const glm::mat3 turn = w == 1 ? full : rotation_x(open * w);
        positions[v] = pivot + turn * (positions[v] - pivot) + w * jaw_shift;
        normals[v] = turn * normals[v];
      }
    }
  }

  // Eyeballs: the pupil widens within the iris, then the eye turns about its centre.
  for (int e = 0; e < 2; ++e) {
    const Eye& eye = eyes_[std::size_t(e)];
    const glm::vec3 centre = model.rig.eyeball_centre[std::size_t(e)];
    auto& positions = out.meshes[eye.mesh].positions;
    const float dilation = value(29 + e);
    if (dilation != 0) {
      const FaceMesh& mesh = model.meshes[eye.mesh];
      const glm::vec3 axis = glm::normalize(model.feature_point(e == 0 ? FeaturePointId{3, 5} : FeaturePointId{3, 6}) - centre);
      const float iris = model.rig.iris_radius, pupil = iris / 3;
      const float widened = std::clamp(pupil + 0.5f * dilation * float(fapu_.irisd), 0.2f * pupil, 0.9f * iris);
      for (const std::uint32_t v : eye.iris) {
        const glm::vec3 offset = mesh.positions[v] - centre;
        const glm::vec3 across = offset - glm::dot(offset, axis) * axis;
        const float r = glm::length(across);
        if (r <= 0) continue;
        const float radius = r <= pupil ? r * widened / pupil : widened + (r - pupil) * (iris - widened) / (iris - pupil);
        positions[v] += across * (radius / r - 1);
      }
    }
    const glm::mat3 turn = rotation_y(value(23 + e) * float(fapu_.au)) * rotation_x(value(25 + e) * float(fapu_.au));
    const glm::vec3 thrust(0, 0, value(27 + e) * float(fapu_.es));
    if (turn != glm::mat3(1) || thrust != glm::vec3(0)) {
      auto& normals = out.meshes[eye.mesh].normals;
      for (std::size_t v = 0; v < positions.size(); ++v) {
        positions[v] = centre + thrust + turn * (positions[v] - centre);
        normals[v] = turn * normals[v];
      }
    }
  }

  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    if (moved[m] && recompute_normals_[m]) topology_[m].smooth_normals(out.meshes[m].positions, out.meshes[m].normals);
  }

  // The head turns about 7.1; the neck follows less toward its base.
  const float pitch = value(48) * float(fapu_.au), yaw = value(49) * float(fapu_.au), roll = value(50) * float(fapu_.au);
  if (pitch != 0 || yaw != 0 || roll != 0) {
    const glm::vec3 head_pivot = model.rig.head_pivot;
    auto turn_by = [&](float w) { return rotation_y(yaw * w) * rotation_x(pitch * w) * rotation_z(roll * w); };
    const glm::mat3 full = head_rotation(values, fapu_);
    for (std::size_t m = 0; m < model.meshes.size(); ++m) {
      const auto& weights = head_weight_[m];
      auto& positions = out.meshes[m].positions;
      auto& normals = out.meshes[m].normals;
      for (std::size_t v = 0; v < positions.size(); ++v) {
        const float w = weights.empty() ? 1.0f : weights[v];
        if (w <= 0) continue;
        const glm::mat3 turn = w == 1 ? full : turn_by(w);
        positions[v] = head_pivot + turn * (positions[v] - head_pivot);
        normals[v] = glm::normalize(turn * normals[v]);
      }
    }
  }
}

}  // namespace m4f::visual::face
