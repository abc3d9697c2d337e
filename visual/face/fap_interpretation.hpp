// The FAP interpretation model of the default face: how each of the 66 low-level FAPs moves the
// model's vertices (fap-semantics.md §3 directions and units, §9 axes and rotation centres; the
// interpretation itself is not normative, Abrantes & Pereira 1999 §IV-A). Decisions I1–I9 in
// docs/DECISIONS.md. The parts:
// - lips: the inner and outer lip FAPs move their feature points; between them a lip vertex
//   follows a smooth curve through the points of its own lip along x, blended from the inner to
//   the outer contour, and fades into the skin around the mouth;
// - jaw: open_jaw turns the jaw about its hinge so that the chin drops by exactly the FAP
//   (thrust and shift translate it); the lower lip, lower teeth, tongue and the lower mouth
//   cavity go with it;
// - eyelids turn about the eyeball centre, so they slide over a sphere;
// - eyeballs turn rigidly about their centres; the pupil widens within the iris;
// - brows, cheeks, nose, chin and ears: raised-cosine fields around their feature points, in
//   surface distance; the brow's three fields overlap and are mixed to stay exact at the points;
// - tongue: tip and body fields, and the roll of its sides;
// - head: turns about 7.1, the neck blending down to its base.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "systems/core/result.hpp"
#include "visual/face/face_model.hpp"
#include "visual/face/mesh_topology.hpp"

namespace m4f::visual::face {

// Low-level FAP values in FAP units, indexed by FAP number (slots 0–2 are unused).
using FapValues = std::array<float, kFapCount + 1>;

struct DeformedMesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
};

struct DeformedFace {
  std::vector<DeformedMesh> meshes;  // FaceModel::meshes order
};

class FapInterpretation {
 public:
  // Invalid when the model lacks what the interpretation needs (a skin mesh with mouth and eye
  // openings at the feature points, the FAPU).
  static systems::Result<FapInterpretation> create(const FaceModel& model);

  // Writes the face for `values` into `out` (resized on first use, then reused).
  void deform(const FapValues& values, DeformedFace& out) const;

  // The head's turn for `values` (FAPs 48–50), about model().rig.head_pivot.
  static glm::mat3 head_rotation(const FapValues& values, const FapuValues& fapu);

  const FapuValues& fapu() const { return fapu_; }
  const FaceModel& model() const { return *model_; }

 private:
  struct Weighted {
    std::uint32_t vertex;
    float weight;
  };
  // A FAP that moves a field of vertices of one mesh along one direction.
  struct FieldFap {
    int fap;
    std::uint32_t mesh;
    glm::vec3 direction;  // model units per FAP unit at weight 1
    std::vector<Weighted> vertices;
  };
  // Fields that overlap and are mixed so that each moves its own point by exactly its FAP.
  struct FieldSet {
    std::vector<std::size_t> fields;  // into fields_
    std::vector<float> inverse;       // k × k, row-major: amounts = inverse × values
  };
  // A lip vertex: where it is along the mouth and between the contours, and how much it follows.
  struct LipVertex {
    std::uint32_t vertex;
    float x;        // along the mouth, in model units
    float upper;    // 1 on the upper lip, 0 on the lower, between at the corners
    float contour_upper, contour_lower;  // 0 at the inner contour, 1 at the outer
    float follow_upper, follow_lower;    // 1 on the lip, fading to 0 in the skin around it
  };
  // The lip feature points of one contour half, right corner to left corner (ascending x).
  struct LipCurve {
    std::array<int, 5> point;     // kFeaturePoints indices
    std::array<float, 5> x;
  };
  struct EyelidVertex {
    std::uint32_t vertex;
    float share;  // fraction of the lid centre's turn
  };
  struct Eyelid {
    int fap;
    int eye;  // 0 left, 1 right
    glm::vec3 centre_point;  // the feature point whose drop the FAP gives (3.1 … 3.4), neutral
    float sign;              // +1: a positive value moves it down, −1: up
    std::vector<EyelidVertex> vertices;
  };
  struct Eye {
    std::uint32_t mesh;
    std::vector<std::uint32_t> iris;  // eyeball vertices inside the iris
  };

  FapInterpretation() = default;
  glm::vec3 lip_point_motion(int point_index, const FapValues& values) const;

  const FaceModel* model_ = nullptr;
  FapuValues fapu_;
  std::vector<MeshTopology> topology_;
  std::uint32_t skin_ = 0;
  std::vector<FieldFap> fields_;
  std::vector<FieldSet> field_sets_;
  std::vector<LipVertex> lips_;
  std::array<LipCurve, 4> lip_curves_{};  // inner upper, inner lower, outer upper, outer lower
  std::vector<Eyelid> eyelids_;
  std::array<Eye, 2> eyes_{};
  std::vector<std::vector<float>> jaw_weight_;   // per mesh, per vertex (empty: none)
  std::vector<std::vector<float>> head_weight_;  // per mesh, per vertex (empty: all 1)
  std::uint32_t tongue_ = UINT32_MAX;
  std::vector<float> tongue_side_;  // per tongue vertex: −1 right … +1 left, for the roll
  glm::vec3 tongue_axis_point_{0};
  std::vector<bool> recompute_normals_;  // per mesh: deformable (true) or rigid (false)
};

}  // namespace m4f::visual::face
