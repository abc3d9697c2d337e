// The FAP interpretation of the default model, FAP by FAP: a value moves the FAP's feature point
// in the standard's direction (fap-semantics.md §3, §9) by value × FAPU, and zero FAPs leave the
// neutral face exactly as it is.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <fmt/format.h>
#include <glm/geometric.hpp>

#include "visual/face/default_model.hpp"
#include "visual/face/face_animator.hpp"
#include "visual/face/fap_interpretation.hpp"

namespace m4f::visual::face {
namespace {

class FapInterpretationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto made = FapInterpretation::create(default_face_model());
    ASSERT_TRUE(made) << made.error().describe();
    interpretation_ = new FapInterpretation(std::move(*made));
  }
  static void TearDownTestSuite() {
    delete interpretation_;
    interpretation_ = nullptr;
  }

  static const FaceModel& model() { return default_face_model(); }
  static glm::vec3 neutral(FeaturePointId id) { return model().feature_point(id); }
  // Where feature point `id` is after one FAP at `value`.
  static glm::vec3 moved(int fap, float value, FeaturePointId id) {
    FapValues values{};
    values[std::size_t(fap)] = value;
    DeformedFace face;
    interpretation_->deform(values, face);
    const VertexRef ref = model().feature_points[*feature_point_index(id)];
    return face.meshes[ref.mesh].positions[ref.vertex];
  }
  static float unit(int fap) { return float(interpretation_->fapu().of(fap_info(fap)->unit)); }

  static FapInterpretation* interpretation_;
};

FapInterpretation* FapInterpretationTest::interpretation_ = nullptr;

glm::vec3 direction_of(Motion motion) {
  switch (motion) {
    case Motion::Up: return {0, 1, 0};
    case Motion::Down: return {0, -1, 0};
    case Motion::Left: return {1, 0, 0};
    case Motion::Right: return {-1, 0, 0};
    case Motion::Forward: return {0, 0, 1};
    default: return {0, 0, 0};
  }
}

TEST_F(FapInterpretationTest, ZeroFapsGiveExactlyTheNeutralMesh) {
  DeformedFace face;
  interpretation_->deform(FapValues{}, face);
  ASSERT_EQ(face.meshes.size(), model().meshes.size());
  for (std::size_t m = 0; m < face.meshes.size(); ++m) {
    EXPECT_EQ(face.meshes[m].positions, model().meshes[m].positions) << model().meshes[m].name;
    EXPECT_EQ(face.meshes[m].normals, model().meshes[m].normals) << model().meshes[m].name;
  }
}

// Every translational FAP whose feature point the table gives: the point moves along the
// standard's direction by value × FAPU, both ways for bidirectional FAPs, and hardly across.
TEST_F(FapInterpretationTest, EachTranslationMovesItsPointByTheFapInFapu) {
  int checked = 0;
  for (int fap = kFirstLowLevelFap; fap <= kFapCount; ++fap) {
    const FapInfo& info = *fap_info(fap);
    if (info.unit == FapUnit::AU || info.positive == Motion::Growing) continue;
    if (fap == 27 || fap == 28) continue;  // eyeball thrust: checked with the pupils below
    const glm::vec3 direction = direction_of(info.positive);
    ASSERT_NE(glm::length(direction), 0) << info.name;
    for (float value : {200.0f, -200.0f}) {
      if (info.direction == FapDirection::Unidirectional && value < 0) continue;
      const glm::vec3 shift = moved(fap, value, info.point) - neutral(info.point);
      const float expected = value * unit(fap);
      const float along = glm::dot(shift, direction);
      const float across = glm::length(shift - along * direction);
      SCOPED_TRACE(fmt::format("FAP {} {} = {} at {}", fap, info.name, value, info.point.label()));
      EXPECT_NEAR(along, expected, 0.02f * std::abs(expected));
      // The jaw turns on its hinge, so the chin also moves back a little as it drops; the lids
      // slide over the eyeball, so they move back as they close.
      const bool turns = fap == 3 || (fap >= 19 && fap <= 22);
      EXPECT_LE(across, (turns ? 0.6f : 0.1f) * std::abs(expected));
    }
    ++checked;
  }
  EXPECT_EQ(checked, 54);  // 66 less the 8 rotations, the 2 eyeball thrusts and the 2 pupils
}

// Eyeballs and head turn their points about their centres by value × AU.
TEST_F(FapInterpretationTest, RotationsTurnByTheFapInAngleUnits) {
  struct Case {
    int fap;
    FeaturePointId point;
    glm::vec3 centre;
    glm::vec3 axis;  // a positive value turns about +axis
  };
  const auto& rig = model().rig;
  const std::vector<Case> cases{
      {23, {3, 5}, rig.eyeball_centre[0], {0, 1, 0}}, {24, {3, 6}, rig.eyeball_centre[1], {0, 1, 0}},
      {25, {3, 5}, rig.eyeball_centre[0], {1, 0, 0}}, {26, {3, 6}, rig.eyeball_centre[1], {1, 0, 0}},
      {48, {9, 3}, rig.head_pivot, {1, 0, 0}},        {49, {9, 3}, rig.head_pivot, {0, 1, 0}},
      {50, {11, 4}, rig.head_pivot, {0, 0, 1}},
  };
  for (const Case& c : cases) {
    const float value = 10000;  // 0.1 rad
    const glm::vec3 before = neutral(c.point) - c.centre, after = moved(c.fap, value, c.point) - c.centre;
    SCOPED_TRACE(fmt::format("FAP {} at {}", c.fap, c.point.label()));
    EXPECT_NEAR(glm::length(after), glm::length(before), 1e-4f);
    // The turn about the axis: the angle between the projections on the plane across it.
    const glm::vec3 b = before - glm::dot(before, c.axis) * c.axis, a = after - glm::dot(after, c.axis) * c.axis;
    const float turn = std::atan2(glm::dot(glm::cross(b, a), c.axis), glm::dot(b, a));
    EXPECT_NEAR(turn, value * 1e-5f, 2e-3f);
  }
  // The standard's senses: yaw looks to the face's left (+x), pitch down, roll tips the head right.
  EXPECT_GT((moved(23, 10000, {3, 5}) - neutral({3, 5})).x, 0);
  EXPECT_LT((moved(25, 10000, {3, 5}) - neutral({3, 5})).y, 0);
  EXPECT_GT((moved(49, 10000, {9, 3}) - neutral({9, 3})).x, 0);
  EXPECT_LT((moved(48, 10000, {9, 3}) - neutral({9, 3})).y, 0);
  EXPECT_LT((moved(50, 10000, {11, 4}) - neutral({11, 4})).x, 0);
}

TEST_F(FapInterpretationTest, EyeballThrustAndPupilDilation) {
  for (int e = 0; e < 2; ++e) {
    const FeaturePointId pupil = e == 0 ? FeaturePointId{3, 5} : FeaturePointId{3, 6};
    const glm::vec3 shift = moved(27 + e, 100, pupil) - neutral(pupil);
    EXPECT_NEAR(shift.z, 100 * unit(27 + e), 1e-5f);
    EXPECT_NEAR(glm::length(glm::vec2(shift.x, shift.y)), 0, 1e-6f);
  }
  // The pupil is a third of the iris; dilate_l_pupil widens its diameter by value × IRISD.
  const FaceModel& m = model();
  const glm::vec3 centre = m.rig.eyeball_centre[0];
  const glm::vec3 axis = glm::normalize(neutral({3, 5}) - centre);
  const FaceMesh& eye = m.meshes[m.feature_points[*feature_point_index({3, 5})].mesh];
  const float pupil = m.rig.iris_radius / 3;
  std::optional<std::uint32_t> rim;
  for (std::uint32_t v = 0; v < eye.positions.size(); ++v) {
    const glm::vec3 offset = eye.positions[v] - centre;
    if (glm::dot(offset, axis) > 0 && std::abs(glm::length(offset - glm::dot(offset, axis) * axis) - pupil) < 0.01f * pupil) {
      rim = v;
      break;
    }
  }
  ASSERT_TRUE(rim) << "the eyeball has no vertex on the pupil's rim";
  FapValues values{};
  values[29] = 100;
  DeformedFace face;
  interpretation_->deform(values, face);
  const glm::vec3 offset = face.meshes[m.feature_points[*feature_point_index({3, 5})].mesh].positions[*rim] - centre;
  const float radius = glm::length(offset - glm::dot(offset, axis) * axis);
  EXPECT_NEAR(2 * (radius - pupil), 100 * unit(29), 0.02f * 100 * unit(29));
}

TEST_F(FapInterpretationTest, TongueRollLiftsBothSides) {
  for (FeaturePointId side : {FeaturePointId{6, 3}, FeaturePointId{6, 4}}) {
    EXPECT_GT((moved(47, 20000, side) - neutral(side)).y, 0) << side.label();
  }
}

// The lips are separate: one lip's FAPs leave the other lip's points where they are.
TEST_F(FapInterpretationTest, OneLipsFapsLeaveTheOtherLip) {
  EXPECT_EQ(moved(5, 300, {2, 2}), neutral({2, 2}));
  EXPECT_EQ(moved(4, 300, {2, 3}), neutral({2, 3}));
  EXPECT_EQ(moved(52, 300, {8, 1}), neutral({8, 1}));
  EXPECT_EQ(moved(51, 300, {8, 2}), neutral({8, 2}));
  // The jaw takes the lower lip and not the upper.
  EXPECT_LT(moved(3, 400, {2, 3}).y, neutral({2, 3}).y - 0.5f * 400 * unit(3));
  EXPECT_NEAR(moved(3, 400, {2, 2}).y, neutral({2, 2}).y, 0.05f * 400 * unit(3));
}

TEST_F(FapInterpretationTest, LeftAndRightFapsMirror) {
  const std::vector<std::pair<int, FeaturePointId>> left{{6, {2, 4}}, {12, {2, 4}}, {31, {4, 1}}, {39, {5, 1}}, {65, {10, 1}}};
  const std::vector<std::pair<int, FeaturePointId>> right{{7, {2, 5}}, {13, {2, 5}}, {32, {4, 2}}, {40, {5, 2}}, {66, {10, 2}}};
  for (std::size_t k = 0; k < left.size(); ++k) {
    const glm::vec3 l = moved(left[k].first, 150, left[k].second) - neutral(left[k].second);
    const glm::vec3 r = moved(right[k].first, 150, right[k].second) - neutral(right[k].second);
    EXPECT_NEAR(l.x, -r.x, 1e-3f * glm::length(l) + 1e-6f) << left[k].first;
    EXPECT_NEAR(l.y, r.y, 1e-3f * glm::length(l) + 1e-6f) << left[k].first;
    EXPECT_NEAR(l.z, r.z, 1e-3f * glm::length(l) + 1e-6f) << left[k].first;
  }
}

// close_t_l_eyelid at 1024 IRISD lowers the lid by the iris diameter, onto the lower lid; the
// lid slides over the eyeball and never through it.
TEST_F(FapInterpretationTest, AClosedEyelidMeetsTheLowerLidOverTheEyeball) {
  FapValues values{};
  values[19] = 1024;
  DeformedFace face;
  interpretation_->deform(values, face);
  const FaceModel& m = model();
  const VertexRef upper = m.feature_points[*feature_point_index({3, 1})];
  EXPECT_NEAR(face.meshes[upper.mesh].positions[upper.vertex].y, neutral({3, 3}).y, 0.03f * 1024 * unit(19));
  const glm::vec3 centre = m.rig.eyeball_centre[0];
  int outside = 0;
  for (std::size_t v = 0; v < face.meshes[upper.mesh].positions.size(); ++v) {
    const glm::vec3 before = m.meshes[upper.mesh].positions[v], after = face.meshes[upper.mesh].positions[v];
    if (before == after || glm::distance(before, centre) < m.rig.eyeball_radius) continue;
    ++outside;
    EXPECT_GE(glm::distance(after, centre), m.rig.eyeball_radius) << "vertex " << v;
  }
  EXPECT_GT(outside, 50);
}

TEST_F(FapInterpretationTest, TheJawTakesTheLowerTeethAndTongueButNotTheUpperTeeth) {
  FapValues values{};
  values[3] = 500;
  DeformedFace face;
  interpretation_->deform(values, face);
  const FaceModel& m = model();
  for (std::size_t k = 0; k < m.meshes.size(); ++k) {
    const FacePart part = m.meshes[k].part;
    const bool follows = part == FacePart::TeethLower || part == FacePart::Tongue;
    if (!follows && part != FacePart::TeethUpper) continue;
    const float drop = m.meshes[k].positions[0].y - face.meshes[k].positions[0].y;
    if (follows) {
      EXPECT_GT(drop, 0.2f * 500 * unit(3)) << m.meshes[k].name;
    } else {
      EXPECT_EQ(drop, 0) << m.meshes[k].name;
    }
  }
}

// --- The animator: completion, visemes, expressions and the definition bits ---------------------

class FaceAnimatorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto made = FaceAnimator::create(default_face_model());
    ASSERT_TRUE(made) << made.error().describe();
    animator_.emplace(std::move(*made));
  }
  std::optional<FaceAnimator> animator_;
};

TEST_F(FaceAnimatorTest, OneSideOfAPairServesBoth) {
  FapFrame frame;
  frame.set_value(6, 120);
  const FapValues values = animator_->resolve(frame);
  EXPECT_EQ(values[6], 120);
  EXPECT_EQ(values[7], 120);
  EXPECT_EQ(values[53], 120);  // and the outer lip corner, from the inner
  EXPECT_EQ(values[54], 120);
}

TEST_F(FaceAnimatorTest, ExpressionsBlendAndLowLevelFapsWin) {
  FapFrame frame;
  frame.set_expression({1, 63, 6, 21, false, false});
  const FapValues joy = expression_faps(1), surprise = expression_faps(6);
  FapValues values = animator_->resolve(frame);
  for (int fap = kFirstLowLevelFap; fap <= kFapCount; ++fap) {
    EXPECT_NEAR(values[std::size_t(fap)], joy[std::size_t(fap)] + surprise[std::size_t(fap)] * 21 / 63, 1e-3f) << fap;
  }
  frame.set_value(3, 17);  // set by the stream: the expression no longer reaches it
  values = animator_->resolve(frame);
  EXPECT_EQ(values[3], 17);
}

TEST_F(FaceAnimatorTest, VisemesBlendBySelectOneShare) {
  FapFrame frame;
  frame.set_viseme({10, 14, 21, false});
  const FapValues values = animator_->resolve(frame);
  const FapValues aa = viseme_faps(10), ou = viseme_faps(14);
  for (int fap = kFirstLowLevelFap; fap <= kFapCount; ++fap) {
    EXPECT_NEAR(values[std::size_t(fap)], aa[std::size_t(fap)] * 21 / 63 + ou[std::size_t(fap)] * 42 / 63, 1e-3f) << fap;
  }
}

TEST_F(FaceAnimatorTest, DefinitionBitsStoreTheSentFapsAsTheViseme) {
  FapFrame defining;
  defining.set_viseme({4, 0, 63, true});
  defining.set_value(3, 333);
  defining.set_value(44, 222);
  static_cast<void>(animator_->resolve(defining));
  FapFrame later;
  later.set_viseme({4, 0, 63, false});
  const FapValues values = animator_->resolve(later);
  EXPECT_EQ(values[3], 333);
  EXPECT_EQ(values[44], 222);
  EXPECT_EQ(values[6], 0);  // the built-in DD set spreads the lips; the defined one does not
}

TEST_F(FaceAnimatorTest, InitFaceMakesTheExpressionTheNewNeutral) {
  FapFrame init;
  init.set_expression({2, 63, 0, 0, true, false});
  const FapValues sadness = expression_faps(2);
  FapValues values = animator_->resolve(init);
  EXPECT_NEAR(values[31], sadness[31], 1e-3f);
  FapFrame later;  // nothing sent: the face stays sad
  later.set_value(3, 100);
  values = animator_->resolve(later);
  EXPECT_NEAR(values[31], sadness[31], 1e-3f);
  EXPECT_NEAR(values[3], 100 + sadness[3], 1e-3f);
}

TEST_F(FaceAnimatorTest, WithoutTheDefinitionBitsNothingIsStored) {
  auto made = FaceAnimator::create(default_face_model(), {false});
  ASSERT_TRUE(made);
  FapFrame defining;
  defining.set_viseme({4, 0, 63, true});
  defining.set_value(3, 333);
  static_cast<void>(made->resolve(defining));
  FapFrame later;
  later.set_viseme({4, 0, 63, false});
  EXPECT_EQ(made->resolve(later)[3], viseme_faps(4)[3]);
}

}  // namespace
}  // namespace m4f::visual::face
