// The FAP, feature point, viseme and expression tables and the FAPU computation, checked row by
// row at spot points and through invariants the spec pack states (../shared/spec/fap-semantics.md
// §2–§6, fba-bitstream.md §7.1). With M4FACE_SPEC set to the spec pack's folder, every row is
// also compared with data/*.csv.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "visual/fap/fap_table.hpp"
#include "visual/fap/fapu.hpp"
#include "visual/fap/feature_points.hpp"
#include "visual/fap/visemes.hpp"

namespace m4f::visual {
namespace {

TEST(FapTable, SizesAndNumbering) {
  EXPECT_EQ(kFapTable.size(), 68u);
  EXPECT_EQ(kFeaturePoints.size(), 84u);
  EXPECT_EQ(kVisemes.size(), 15u);      // "none" and the 14 visemes
  EXPECT_EQ(kExpressions.size(), 7u);   // neutral and the 6 expressions
  for (int n = 1; n <= kFapCount; ++n) EXPECT_EQ(fap_info(n)->number, n);
  EXPECT_EQ(fap_info(0), nullptr);
  EXPECT_EQ(fap_info(69), nullptr);
}

TEST(FapTable, SpotChecks) {
  const FapInfo& open_jaw = *fap_info(3);
  EXPECT_EQ(open_jaw.name, "open_jaw");
  EXPECT_EQ(open_jaw.unit, FapUnit::MNS);
  EXPECT_EQ(open_jaw.direction, FapDirection::Unidirectional);
  EXPECT_EQ(open_jaw.positive, Motion::Down);
  EXPECT_EQ(open_jaw.group, 2);
  EXPECT_EQ(open_jaw.point, (FeaturePointId{2, 1}));
  EXPECT_EQ(open_jaw.quant_step, 4);
  EXPECT_EQ(open_jaw.i_max, 1080);
  EXPECT_EQ(open_jaw.p_max, 360);

  const FapInfo& raise_b_midlip = *fap_info(5);
  EXPECT_EQ(raise_b_midlip.unit, FapUnit::MNS);
  EXPECT_EQ(raise_b_midlip.positive, Motion::Up);
  EXPECT_EQ(raise_b_midlip.i_min, -1860);
  EXPECT_EQ(raise_b_midlip.p_min, -600);
  EXPECT_EQ(raise_b_midlip.quant_step, 2);

  const FapInfo& stretch = *fap_info(6);
  EXPECT_EQ(stretch.name, "stretch_l_cornerlip");
  EXPECT_EQ(stretch.bifs_name, "stretch_l_corner");
  EXPECT_EQ(stretch.unit, FapUnit::MW);
  EXPECT_EQ(stretch.positive, Motion::Left);
  EXPECT_EQ(stretch.point, (FeaturePointId{2, 4}));

  EXPECT_EQ(fap_info(10)->bifs_name, "lower_b_lip_lm");
  EXPECT_EQ(fap_info(11)->bifs_name, "lower_b_lip_rm");
  EXPECT_EQ(fap_info(15)->unit, FapUnit::MW);
  EXPECT_EQ(fap_info(15)->positive, Motion::Right);
  EXPECT_EQ(fap_info(18)->point, (FeaturePointId{2, 10}));
  EXPECT_EQ(fap_info(18)->i_max, 420);

  const FapInfo& eyelid = *fap_info(19);
  EXPECT_EQ(eyelid.name, "close_t_l_eyelid");
  EXPECT_EQ(eyelid.unit, FapUnit::IRISD);  // not MNS, as Xface scales it
  EXPECT_EQ(eyelid.p_max, 600);
  EXPECT_EQ(fap_info(21)->i_max, 600);
  EXPECT_EQ(fap_info(21)->p_max, 240);

  const FapInfo& yaw = *fap_info(24);
  EXPECT_EQ(yaw.unit, FapUnit::AU);
  EXPECT_EQ(yaw.positive, Motion::Left);  // both eyes positive to the left
  EXPECT_EQ(yaw.quant_step, 128);
  EXPECT_EQ(yaw.i_max, 1200);
  EXPECT_EQ(yaw.p_max, 420);
  EXPECT_EQ(fap_info(26)->i_max, 900);

  EXPECT_EQ(fap_info(28)->name, "thrust_r_eyeball");
  EXPECT_EQ(fap_info(28)->unit, FapUnit::ES);
  EXPECT_EQ(fap_info(29)->positive, Motion::Growing);
  EXPECT_EQ(fap_info(29)->direction, FapDirection::Bidirectional);
  EXPECT_EQ(fap_info(31)->unit, FapUnit::ENS);
  EXPECT_EQ(fap_info(31)->quant_step, 2);
  EXPECT_EQ(fap_info(37)->positive, Motion::Right);
  EXPECT_EQ(fap_info(38)->positive, Motion::Left);
  EXPECT_EQ(fap_info(39)->unit, FapUnit::ES);
  EXPECT_EQ(fap_info(43)->unit, FapUnit::MW);
  EXPECT_EQ(fap_info(44)->unit, FapUnit::MNS);

  const FapInfo& roll = *fap_info(47);
  EXPECT_EQ(roll.name, "tongue_roll");
  EXPECT_EQ(roll.unit, FapUnit::AU);
  EXPECT_EQ(roll.positive, Motion::ConcaveUpward);
  EXPECT_EQ(roll.point, (FeaturePointId{6, 3}));
  EXPECT_EQ(roll.second_point, (FeaturePointId{6, 4}));
  EXPECT_EQ(roll.quant_step, 512);

  const FapInfo& pitch = *fap_info(48);
  EXPECT_EQ(pitch.name, "head_pitch");
  EXPECT_EQ(pitch.quant_step, 170);
  EXPECT_EQ(pitch.i_max, 1860);
  EXPECT_EQ(pitch.p_min, -600);
  EXPECT_EQ(fap_info(50)->positive, Motion::Right);

  EXPECT_EQ(fap_info(53)->name, "stretch_l_cornerlip_o");
  EXPECT_EQ(fap_info(53)->bifs_name, "stretch_l_cornerlip");
  EXPECT_EQ(fap_info(58)->point, (FeaturePointId{8, 8}));
  EXPECT_EQ(fap_info(61)->i_max, 540);
  EXPECT_EQ(fap_info(61)->p_max, 120);
  EXPECT_EQ(fap_info(63)->i_max, 680);
  EXPECT_EQ(fap_info(64)->point, (FeaturePointId{9, 3}));
  EXPECT_EQ(fap_info(66)->p_max, 240);
  EXPECT_EQ(fap_info(68)->name, "pull_r_ear");
  EXPECT_EQ(fap_info(68)->point, (FeaturePointId{10, 4}));
  EXPECT_EQ(fap_info(68)->p_max, 300);
}

TEST(FapTable, Groups) {
  // fba-bitstream.md §5: group sizes 2, 16, 12, 8, 4, 5, 3, 10, 4, 4.
  const std::vector<int> sizes{2, 16, 12, 8, 4, 5, 3, 10, 4, 4};
  for (std::size_t g = 0; g < kFapGroups.size(); ++g) EXPECT_EQ(kFapGroups[g].size(), sizes[g]) << "group " << g + 1;
  for (const FapInfo& fap : kFapTable) {
    const FapGroupInfo& group = kFapGroups[fap.group - 1];
    EXPECT_GE(fap.number, group.first_fap);
    EXPECT_LE(fap.number, group.last_fap);
  }
}

TEST(FapTable, Invariants) {
  std::set<int> unidirectional;
  std::map<int, std::set<int>> by_step;
  for (const FapInfo& fap : kFapTable) {
    if (fap.direction == FapDirection::Unidirectional) unidirectional.insert(fap.number);
    by_step[fap.quant_step].insert(fap.number);
    if (fap.number >= kFirstLowLevelFap) {
      EXPECT_NE(fap.unit, FapUnit::None) << fap.number;
      EXPECT_NE(fap.positive, Motion::None) << fap.number;
      EXPECT_TRUE(feature_point_index(fap.point)) << fap.number;
      EXPECT_LT(fap.p_max, fap.i_max) << fap.number;
      // Every default alphabet is symmetric, the unidirectional ones included (decision F2).
      EXPECT_EQ(fap.i_min, -fap.i_max) << fap.number;
      EXPECT_EQ(fap.p_min, -fap.p_max) << fap.number;
    } else {
      EXPECT_EQ(fap.unit, FapUnit::None);
      EXPECT_TRUE(fap.point.none());
    }
    if (fap.name != fap.bifs_name) {
      EXPECT_TRUE(fap.number == 6 || fap.number == 7 || fap.number == 10 || fap.number == 11 || fap.number == 53 ||
                  fap.number == 54);
    }
  }
  EXPECT_EQ(unidirectional, (std::set<int>{3, 14, 41, 42, 47}));
  // fba-bitstream.md §7.1.
  EXPECT_EQ(by_step[4], (std::set<int>{3}));
  EXPECT_EQ(by_step[128], (std::set<int>{23, 24, 25, 26}));
  EXPECT_EQ(by_step[170], (std::set<int>{48, 49, 50}));
  EXPECT_EQ(by_step[512], (std::set<int>{47}));
  std::set<int> step2;
  for (int n = 4; n <= 13; ++n) step2.insert(n);
  for (int n = 31; n <= 36; ++n) step2.insert(n);
  for (int n = 39; n <= 42; ++n) step2.insert(n);
  for (int n = 51; n <= 60; ++n) step2.insert(n);
  EXPECT_EQ(by_step[2], step2);
  EXPECT_EQ(by_step.size(), 6u);  // 1, 2, 4, 128, 170, 512
}

TEST(FapTable, FeaturePointsMovedByFapsAreExactlyTheFapAnchors) {
  std::set<std::string> anchors;
  for (const FapInfo& fap : kFapTable) {
    if (!fap.point.none()) anchors.insert(fap.point.label());
    if (!fap.second_point.none()) anchors.insert(fap.second_point.label());
  }
  std::set<std::string> moved;
  for (const FeaturePointInfo& point : kFeaturePoints) {
    if (point.moved_by_faps) moved.insert(point.id.label());
  }
  EXPECT_EQ(anchors, moved);
  EXPECT_EQ(moved.size(), 46u);  // fap-semantics.md §5: 10+6+6+4+4+1+8+3+4
}

TEST(FapTable, PinnedDecisions) {
  // F1: fba_object_coding_type is 1 bit wide (conflict C1).
  EXPECT_EQ(kFbaObjectCodingTypeBits, 1);
  // F2: unidirectional FAPs keep VisageSDK's symmetric intra range (conflict C2).
  EXPECT_EQ(fap_info(3)->i_min, -1080);
  EXPECT_EQ(fap_info(14)->i_min, -600);
  // F3: lift_l/r_cheek ±600 and tongue_roll ±1080, VisageSDK's values, not Greta's ±900 / ±300 (C3).
  for (int n : {41, 42}) {
    EXPECT_EQ(fap_info(n)->i_min, -600);
    EXPECT_EQ(fap_info(n)->i_max, 600);
    EXPECT_EQ(fap_info(n)->p_max, 180);
  }
  EXPECT_EQ(fap_info(47)->i_min, -1080);
  EXPECT_EQ(fap_info(47)->i_max, 1080);
  EXPECT_EQ(fap_info(47)->p_max, 420);
  // F4: the eyeball and head rotations keep their anchors 3.5/3.6/7.1, flagged uncertain (C10).
  std::set<int> uncertain;
  for (const FapInfo& fap : kFapTable) {
    if (fap.point_uncertain) uncertain.insert(fap.number);
  }
  EXPECT_EQ(uncertain, (std::set<int>{23, 24, 25, 26, 48, 49, 50}));
  EXPECT_EQ(fap_info(25)->point, (FeaturePointId{3, 5}));
  EXPECT_EQ(fap_info(49)->point, (FeaturePointId{7, 1}));
  // F5: 01 = retain, 10 = interpolate (conflict C4).
  EXPECT_EQ(int(FapMaskType::None), 0);
  EXPECT_EQ(int(FapMaskType::Retain), 1);
  EXPECT_EQ(int(FapMaskType::Interpolate), 2);
  EXPECT_EQ(int(FapMaskType::All), 3);
}

TEST(FapTable, NamesInBothNamings) {
  EXPECT_EQ(find_fap("open_jaw")->number, 3);
  EXPECT_EQ(find_fap("pull_r_ear", FapNaming::Bifs)->number, 68);
  // F7: the two colliding names go to the preferred naming; the others are found in either.
  EXPECT_EQ(find_fap("stretch_l_cornerlip")->number, 6);
  EXPECT_EQ(find_fap("stretch_l_cornerlip", FapNaming::Bifs)->number, 53);
  EXPECT_EQ(find_fap("stretch_r_cornerlip", FapNaming::Bifs)->number, 54);
  EXPECT_EQ(find_fap("stretch_l_cornerlip_o", FapNaming::Bifs)->number, 53);
  EXPECT_EQ(find_fap("stretch_l_corner")->number, 6);
  EXPECT_EQ(find_fap("lower_b_lip_lm")->number, 10);
  EXPECT_EQ(find_fap("raise_b_lip_rm", FapNaming::Bifs)->number, 11);
  EXPECT_EQ(find_fap("thrust_r_eyebal"), nullptr);  // VisageSDK's typo is not a name
  EXPECT_EQ(find_fap(""), nullptr);
  EXPECT_EQ(fapu_name(FapUnit::IRISD), "IRISD");
  EXPECT_EQ(fapu_name(FapUnit::None), "");
}

TEST(FeaturePoints, LabelsAndIndices) {
  EXPECT_EQ(kFeaturePoints.front().id.label(), "2.1");
  EXPECT_EQ(kFeaturePoints.back().id.label(), "11.6");
  EXPECT_EQ(*feature_point_index({2, 1}), 0u);
  EXPECT_EQ(*feature_point_index({3, 1}), 14u);
  EXPECT_EQ(*feature_point_index({9, 15}), 67u);
  EXPECT_EQ(*feature_point_index({11, 6}), 83u);
  EXPECT_FALSE(feature_point_index({1, 1}));   // there is no group 1
  EXPECT_FALSE(feature_point_index({7, 2}));
  EXPECT_FALSE(feature_point_index({12, 1}));  // VisageSDK's extra group
  EXPECT_FALSE(feature_point_index({2, 0}));
  EXPECT_EQ(kFeaturePoints[*feature_point_index({9, 15})].description, "bottom middle edge of nose");
  EXPECT_EQ(kFeaturePoints[*feature_point_index({3, 5})].description, "centre of the pupil of the left eye");
  EXPECT_FALSE(kFeaturePoints[*feature_point_index({8, 9})].moved_by_faps);
  EXPECT_EQ(parse_feature_point("10.10"), (FeaturePointId{10, 10}));
  EXPECT_EQ(parse_feature_point("3.5"), (FeaturePointId{3, 5}));
  for (const char* bad : {"", "3", "3.", ".5", "3.15", "1.1", "3.5x", "-3.5", "3.5.1", "300.1"}) {
    EXPECT_FALSE(parse_feature_point(bad)) << bad;
  }
  unsigned total = 0;
  for (const auto& group : kFeaturePointGroups) total += group.count;
  EXPECT_EQ(total, 84u);
}

TEST(Visemes, CodesAndNames) {
  EXPECT_EQ(kVisemes[0].label, "none");
  EXPECT_EQ(kVisemes[1].phonemes, "p b m");
  EXPECT_EQ(kVisemes[6].phonemes, "tS dZ S");
  EXPECT_EQ(kVisemes[7].label, "SS");
  EXPECT_EQ(kVisemes[10].phonemes, "A:");
  EXPECT_EQ(kVisemes[14].label, "ou");
  EXPECT_EQ(kExpressions[0].name, "neutral");
  EXPECT_EQ(kExpressions[1].name, "joy");
  EXPECT_EQ(kExpressions[3].name, "anger");
  EXPECT_EQ(kExpressions[6].name, "surprise");
  EXPECT_EQ(kVisemeSelectMax, 14);
  EXPECT_EQ(kExpressionSelectMax, 6);
  EXPECT_EQ(kBlendMax, 63);
}

// A face in model units: eyes 60 apart at y = 40, irises 10 high, nose bottom at y = 0, inner
// upper lip at y = −20, mouth 50 wide.
FeaturePointSet synthetic_face() {
  FeaturePointSet points;
  points.set({3, 1}, {-30, 45, 0});
  points.set({3, 3}, {-30, 35, 0});
  points.set({3, 2}, {30, 46, 0});
  points.set({3, 4}, {30, 34, 0});
  points.set({3, 5}, {-30, 40, 0});
  points.set({3, 6}, {30, 40, 0});
  points.set({9, 15}, {0, 0, 5});
  points.set({2, 2}, {0, -20, 4});
  points.set({8, 3}, {-25, -22, 3});
  points.set({8, 4}, {25, -22, 3});
  return points;
}

TEST(Fapu, FromTheStandardPairs) {
  auto fapu = compute_fapu(synthetic_face());
  ASSERT_TRUE(fapu) << fapu.error().describe();
  EXPECT_DOUBLE_EQ(fapu->fapu.irisd, 10.0 / 1024);
  EXPECT_DOUBLE_EQ(fapu->fapu.es, 60.0 / 1024);
  EXPECT_DOUBLE_EQ(fapu->fapu.ens, 40.0 / 1024);
  EXPECT_DOUBLE_EQ(fapu->fapu.mns, 20.0 / 1024);
  EXPECT_DOUBLE_EQ(fapu->fapu.mw, 50.0 / 1024);
  // AU is 1e-5 rad, not a distance divided by 1024.
  EXPECT_DOUBLE_EQ(fapu->fapu.au, 1e-5);
  EXPECT_DOUBLE_EQ(fapu->fapu.of(FapUnit::AU), 1e-5);
  EXPECT_DOUBLE_EQ(fapu->fapu.of(FapUnit::MW), 50.0 / 1024);
  for (const auto& m : fapu->measurements) EXPECT_FALSE(m.fallback) << fapu_name(m.unit);
  EXPECT_EQ(fapu->measurements[2].from, (FeaturePointId{3, 5}));
  EXPECT_EQ(fapu->measurements[2].to, (FeaturePointId{9, 15}));
  EXPECT_EQ(fapu->measurements[3].axis, Axis::Y);
  EXPECT_DOUBLE_EQ(fapu->measurements[4].base, 50.0);
}

TEST(Fapu, FallbackPairs) {
  // F6: without the pupils, ES0 comes from 3.1/3.2 and ENS0 from 3.11; without 2.2, MNS0 from 8.3.
  FeaturePointSet points;
  points.set({3, 1}, {-31, 45, 0});
  points.set({3, 3}, {-31, 36, 0});
  points.set({3, 2}, {31, 45, 0});
  points.set({3, 11}, {-15, 41, 0});
  points.set({9, 15}, {0, 1, 5});
  points.set({8, 3}, {-25, -22, 3});
  points.set({8, 4}, {25, -22, 3});
  auto fapu = compute_fapu(points);
  ASSERT_TRUE(fapu) << fapu.error().describe();
  EXPECT_FALSE(fapu->measurements[0].fallback);
  EXPECT_DOUBLE_EQ(fapu->fapu.irisd, 9.0 / 1024);
  EXPECT_TRUE(fapu->measurements[1].fallback);
  EXPECT_EQ(fapu->measurements[1].from, (FeaturePointId{3, 1}));
  EXPECT_DOUBLE_EQ(fapu->fapu.es, 62.0 / 1024);
  EXPECT_TRUE(fapu->measurements[2].fallback);
  EXPECT_EQ(fapu->measurements[2].from, (FeaturePointId{3, 11}));
  EXPECT_DOUBLE_EQ(fapu->fapu.ens, 40.0 / 1024);
  EXPECT_TRUE(fapu->measurements[3].fallback);
  EXPECT_EQ(fapu->measurements[3].to, (FeaturePointId{8, 3}));
  EXPECT_DOUBLE_EQ(fapu->fapu.mns, 23.0 / 1024);
  // IRISD0 falls back to the right eye, ENS0 to 3.7 last.
  FeaturePointSet right = synthetic_face();
  FeaturePointSet only_right;
  for (const FeaturePointId id : {FeaturePointId{3, 2}, FeaturePointId{3, 4}, FeaturePointId{3, 6}, FeaturePointId{3, 13},
                                  FeaturePointId{3, 14}, FeaturePointId{9, 15}, FeaturePointId{2, 2},
                                  FeaturePointId{8, 3}, FeaturePointId{8, 4}}) {
    if (right.get(id)) only_right.set(id, *right.get(id));
  }
  only_right.set({3, 13}, {-29, 47, 0});
  only_right.set({3, 14}, {29, 47, 0});
  only_right.set({3, 7}, {-40, 39, 0});
  fapu = compute_fapu(only_right);
  ASSERT_TRUE(fapu) << fapu.error().describe();
  EXPECT_EQ(fapu->measurements[0].from, (FeaturePointId{3, 2}));
  EXPECT_DOUBLE_EQ(fapu->fapu.irisd, 12.0 / 1024);
  EXPECT_EQ(fapu->measurements[1].from, (FeaturePointId{3, 13}));
  EXPECT_DOUBLE_EQ(fapu->fapu.es, 58.0 / 1024);
  EXPECT_EQ(fapu->measurements[2].from, (FeaturePointId{3, 7}));
}

TEST(Fapu, MissingOrDegeneratePointsAreErrors) {
  FeaturePointSet points = synthetic_face();
  FeaturePointSet no_mouth;
  for (const auto& info : kFeaturePoints) {
    if (points.get(info.id) && !(info.id == FeaturePointId{8, 4})) no_mouth.set(info.id, *points.get(info.id));
  }
  auto fapu = compute_fapu(no_mouth);
  ASSERT_FALSE(fapu);
  EXPECT_EQ(fapu.error().code, systems::Errc::Invalid);
  EXPECT_EQ(fapu.error().message, "MW0 needs feature points 8.3/8.4; none of these pairs is present");

  points.set({3, 6}, {-30, 40, 0});  // both pupils at the same x
  fapu = compute_fapu(points);
  ASSERT_FALSE(fapu);
  EXPECT_EQ(fapu.error().message, "ES0 from 3.5 and 3.6 is 0: a neutral face needs a positive distance");

  EXPECT_FALSE(compute_fapu(FeaturePointSet{}));
}

// --- The CSVs of the spec pack, when M4FACE_SPEC names its folder. ---------------------------

// RFC 4180 rows; the header row gives the keys.
std::vector<std::map<std::string, std::string>> read_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false;
  char c = 0;
  while (in.get(c)) {
    if (quoted) {
      if (c == '"') {
        if (in.peek() == '"') {
          field += '"';
          in.get(c);
        } else {
          quoted = false;
        }
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      row.push_back(std::move(field));
      field.clear();
    } else if (c == '\n') {
      row.push_back(std::move(field));
      field.clear();
      rows.push_back(std::move(row));
      row.clear();
    } else if (c != '\r') {
      field += c;
    }
  }
  std::vector<std::map<std::string, std::string>> out;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    std::map<std::string, std::string> keyed;
    for (std::size_t i = 0; i < rows[0].size() && i < rows[r].size(); ++i) keyed[rows[0][i]] = rows[r][i];
    out.push_back(std::move(keyed));
  }
  return out;
}

std::filesystem::path spec_data_or_skip() {
  const char* spec = std::getenv("M4FACE_SPEC");
  if (spec == nullptr || *spec == '\0') return {};
  return std::filesystem::path(spec) / "data";
}

std::string unit_text(FapUnit unit) { return unit == FapUnit::None ? "na" : std::string(fapu_name(unit)); }

std::string direction_text(FapDirection direction) {
  switch (direction) {
    case FapDirection::HighLevel: return "na";
    case FapDirection::Unidirectional: return "U";
    case FapDirection::Bidirectional: return "B";
  }
  return "?";
}

std::string motion_text(Motion motion) {
  switch (motion) {
    case Motion::None: return "na";
    case Motion::Up: return "up";
    case Motion::Down: return "down";
    case Motion::Left: return "left";
    case Motion::Right: return "right";
    case Motion::Forward: return "forward";
    case Motion::Growing: return "growing";
    case Motion::ConcaveUpward: return "concave upward";
  }
  return "?";
}

TEST(FapTableAgainstSpec, EveryRowOfTheCsvs) {
  const auto data = spec_data_or_skip();
  if (data.empty()) GTEST_SKIP() << "M4FACE_SPEC is not set: the CSV comparison is skipped";
  ASSERT_TRUE(std::filesystem::exists(data / "fap_table.csv")) << data;

  const auto faps = read_csv(data / "fap_table.csv");
  ASSERT_EQ(faps.size(), kFapTable.size());
  for (const auto& row : faps) {
    const FapInfo& fap = *fap_info(std::stoi(row.at("fap")));
    SCOPED_TRACE("FAP " + row.at("fap"));
    EXPECT_EQ(fap.name, row.at("name"));
    EXPECT_EQ(unit_text(fap.unit), row.at("fapu"));
    EXPECT_EQ(direction_text(fap.direction), row.at("uni_bi"));
    EXPECT_EQ(motion_text(fap.positive), row.at("positive_motion"));
    EXPECT_EQ(std::to_string(fap.group), row.at("group"));
    EXPECT_EQ(std::to_string(fap.quant_step), row.at("quant_step_QP"));
    const std::string& point = row.at("fdp_feature_point");
    if (point == "na") {
      EXPECT_TRUE(fap.point.none());
    } else {
      EXPECT_EQ(point.rfind(fap.point.label(), 0), 0u) << point;
      EXPECT_EQ(fap.point_uncertain, point.find('(') != std::string::npos) << point;
      if (!fap.second_point.none()) {
        EXPECT_NE(point.find(" and " + fap.second_point.label()), std::string::npos);
      }
    }
    const auto range = [&](const char* key) { return row.at(key).empty() ? 0 : std::stoi(row.at(key)); };
    EXPECT_EQ(fap.i_min, range("i_min"));
    EXPECT_EQ(fap.i_max, range("i_max"));
    EXPECT_EQ(fap.p_min, range("p_min"));
    EXPECT_EQ(fap.p_max, range("p_max"));
    if (fap.name != fap.bifs_name) {
      EXPECT_NE(row.at("notes").find(std::string(fap.bifs_name)), std::string::npos);
    }
  }

  const auto groups = read_csv(data / "fap_groups.csv");
  ASSERT_EQ(groups.size(), kFapGroups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) {
    EXPECT_EQ(std::to_string(kFapGroups[g].first_fap), groups[g].at("fap_first"));
    EXPECT_EQ(std::to_string(kFapGroups[g].last_fap), groups[g].at("fap_last"));
    EXPECT_EQ(std::to_string(kFapGroups[g].first_fap - 1), groups[g].at("mask_index_0based_start"));
  }

  const auto points = read_csv(data / "feature_points.csv");
  ASSERT_EQ(points.size(), kFeaturePoints.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(kFeaturePoints[i].id.label(), points[i].at("fp"));
    EXPECT_EQ(kFeaturePoints[i].description, points[i].at("description_paraphrased"));
    EXPECT_EQ(kFeaturePoints[i].moved_by_faps, points[i].at("affected_by_faps") == "yes");
  }
  const auto sizes = read_csv(data / "feature_point_group_sizes.csv");
  ASSERT_EQ(sizes.size(), kFeaturePointGroups.size());
  for (std::size_t g = 0; g < sizes.size(); ++g) {
    EXPECT_EQ(std::to_string(kFeaturePointGroups[g].group), sizes[g].at("group"));
    EXPECT_EQ(std::to_string(kFeaturePointGroups[g].count), sizes[g].at("num_points"));
  }

  const auto visemes = read_csv(data / "visemes.csv");
  ASSERT_EQ(visemes.size(), kVisemes.size());
  for (std::size_t i = 0; i < visemes.size(); ++i) {
    EXPECT_EQ(kVisemes[i].label, visemes[i].at("label"));
    if (i > 0) {
      EXPECT_EQ(visemes[i].at("phonemes").rfind(std::string(kVisemes[i].phonemes), 0), 0u);
    }
  }
  const auto expressions = read_csv(data / "expressions.csv");
  ASSERT_EQ(expressions.size(), kExpressions.size());
  for (std::size_t i = 0; i < expressions.size(); ++i) {
    EXPECT_EQ(expressions[i].at("name").rfind(std::string(kExpressions[i].name), 0), 0u);
    EXPECT_EQ(kExpressions[i].description, expressions[i].at("textual_description_paraphrased"));
  }
}

}  // namespace
}  // namespace m4f::visual
