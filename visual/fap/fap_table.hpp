// The 68 facial animation parameters and their groups: the FAP table of ISO/IEC 14496-2's face
// and body animation annex, whose text was not available. Source, as rebuilt by the spec pack:
// ../shared/spec/fap-semantics.md §2–§3, data/fap_table.csv and data/fap_groups.csv. FAPU,
// direction and group are [high]; the feature points are [high] except those marked
// point_uncertain [medium]; QP is [medium] ([high] for FAPs 1–5); the default ranges are
// [medium], with the conflicts C2 and C3 of fba-bitstream.md §14 settled by decisions F2 and F3
// (docs/DECISIONS.md).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "systems/core/precondition.hpp"
#include "visual/fap/feature_points.hpp"

namespace m4f::visual {

inline constexpr int kFapCount = 68;
inline constexpr int kVisemeFap = 1;
inline constexpr int kExpressionFap = 2;
inline constexpr int kFirstLowLevelFap = 3;

// Face animation parameter units (fap-semantics.md §4); None for the high-level FAPs 1 and 2.
enum class FapUnit : std::uint8_t { None, IRISD, ES, ENS, MNS, MW, AU };

enum class FapDirection : std::uint8_t { HighLevel, Unidirectional, Bidirectional };

// Which way a positive value moves; left and right are the face's own sides.
enum class Motion : std::uint8_t { None, Up, Down, Left, Right, Forward, Growing, ConcaveUpward };

struct FapInfo {
  std::uint8_t number;
  std::string_view name;       // ISO/IEC 14496-2
  std::string_view bifs_name;  // the field of the BIFS FAP node (14496-1); six differ
  FapUnit unit;
  FapDirection direction;
  Motion positive;
  std::uint8_t group;
  FeaturePointId point;         // the point the FAP moves; none for FAPs 1 and 2
  FeaturePointId second_point;  // tongue_roll moves 6.3 and 6.4
  bool point_uncertain;         // conflict C10: the standard may say "na" (decision F4)
  std::uint16_t quant_step;     // QP of frame-based coding (fba-bitstream.md §7.1)
  // Default intra (i) and inter (p) ranges in quantised units, value / QP (fba-bitstream.md
  // §7.2); 0 for FAPs 1 and 2, whose sub-fields have their own alphabets.
  std::int16_t i_min, i_max, p_min, p_max;
};

inline constexpr std::array<FapInfo, kFapCount> kFapTable{{
    {1, "viseme", "viseme", FapUnit::None, FapDirection::HighLevel, Motion::None, 1, {}, {}, false, 1, 0, 0, 0, 0},
    {2, "expression", "expression", FapUnit::None, FapDirection::HighLevel, Motion::None, 1, {}, {}, false, 1, 0, 0, 0, 0},
    {3, "open_jaw", "open_jaw", FapUnit::MNS, FapDirection::Unidirectional, Motion::Down, 2, {2, 1}, {}, false, 4, -1080, 1080, -360, 360},
    {4, "lower_t_midlip", "lower_t_midlip", FapUnit::MNS, FapDirection::Bidirectional, Motion::Down, 2, {2, 2}, {}, false, 2, -600, 600, -180, 180},
    {5, "raise_b_midlip", "raise_b_midlip", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 2, {2, 3}, {}, false, 2, -1860, 1860, -600, 600},
    {6, "stretch_l_cornerlip", "stretch_l_corner", FapUnit::MW, FapDirection::Bidirectional, Motion::Left, 2, {2, 4}, {}, false, 2, -600, 600, -180, 180},
    {7, "stretch_r_cornerlip", "stretch_r_corner", FapUnit::MW, FapDirection::Bidirectional, Motion::Right, 2, {2, 5}, {}, false, 2, -600, 600, -180, 180},
    {8, "lower_t_lip_lm", "lower_t_lip_lm", FapUnit::MNS, FapDirection::Bidirectional, Motion::Down, 2, {2, 6}, {}, false, 2, -600, 600, -180, 180},
    {9, "lower_t_lip_rm", "lower_t_lip_rm", FapUnit::MNS, FapDirection::Bidirectional, Motion::Down, 2, {2, 7}, {}, false, 2, -600, 600, -180, 180},
    {10, "raise_b_lip_lm", "lower_b_lip_lm", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 2, {2, 8}, {}, false, 2, -1860, 1860, -600, 600},
    {11, "raise_b_lip_rm", "lower_b_lip_rm", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 2, {2, 9}, {}, false, 2, -1860, 1860, -600, 600},
    {12, "raise_l_cornerlip", "raise_l_cornerlip", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 2, {2, 4}, {}, false, 2, -600, 600, -180, 180},
    {13, "raise_r_cornerlip", "raise_r_cornerlip", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 2, {2, 5}, {}, false, 2, -600, 600, -180, 180},
    {14, "thrust_jaw", "thrust_jaw", FapUnit::MNS, FapDirection::Unidirectional, Motion::Forward, 2, {2, 1}, {}, false, 1, -600, 600, -180, 180},
    {15, "shift_jaw", "shift_jaw", FapUnit::MW, FapDirection::Bidirectional, Motion::Right, 2, {2, 1}, {}, false, 1, -1080, 1080, -360, 360},
    {16, "push_b_lip", "push_b_lip", FapUnit::MNS, FapDirection::Bidirectional, Motion::Forward, 2, {2, 3}, {}, false, 1, -1080, 1080, -360, 360},
    {17, "push_t_lip", "push_t_lip", FapUnit::MNS, FapDirection::Bidirectional, Motion::Forward, 2, {2, 2}, {}, false, 1, -1080, 1080, -360, 360},
    {18, "depress_chin", "depress_chin", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 2, {2, 10}, {}, false, 1, -420, 420, -180, 180},
    {19, "close_t_l_eyelid", "close_t_l_eyelid", FapUnit::IRISD, FapDirection::Bidirectional, Motion::Down, 3, {3, 1}, {}, false, 1, -1080, 1080, -600, 600},
    {20, "close_t_r_eyelid", "close_t_r_eyelid", FapUnit::IRISD, FapDirection::Bidirectional, Motion::Down, 3, {3, 2}, {}, false, 1, -1080, 1080, -600, 600},
    {21, "close_b_l_eyelid", "close_b_l_eyelid", FapUnit::IRISD, FapDirection::Bidirectional, Motion::Up, 3, {3, 3}, {}, false, 1, -600, 600, -240, 240},
    {22, "close_b_r_eyelid", "close_b_r_eyelid", FapUnit::IRISD, FapDirection::Bidirectional, Motion::Up, 3, {3, 4}, {}, false, 1, -600, 600, -240, 240},
    {23, "yaw_l_eyeball", "yaw_l_eyeball", FapUnit::AU, FapDirection::Bidirectional, Motion::Left, 3, {3, 5}, {}, true, 128, -1200, 1200, -420, 420},
    {24, "yaw_r_eyeball", "yaw_r_eyeball", FapUnit::AU, FapDirection::Bidirectional, Motion::Left, 3, {3, 6}, {}, true, 128, -1200, 1200, -420, 420},
    {25, "pitch_l_eyeball", "pitch_l_eyeball", FapUnit::AU, FapDirection::Bidirectional, Motion::Down, 3, {3, 5}, {}, true, 128, -900, 900, -300, 300},
    {26, "pitch_r_eyeball", "pitch_r_eyeball", FapUnit::AU, FapDirection::Bidirectional, Motion::Down, 3, {3, 6}, {}, true, 128, -900, 900, -300, 300},
    {27, "thrust_l_eyeball", "thrust_l_eyeball", FapUnit::ES, FapDirection::Bidirectional, Motion::Forward, 3, {3, 5}, {}, false, 1, -600, 600, -180, 180},
    {28, "thrust_r_eyeball", "thrust_r_eyeball", FapUnit::ES, FapDirection::Bidirectional, Motion::Forward, 3, {3, 6}, {}, false, 1, -600, 600, -180, 180},
    {29, "dilate_l_pupil", "dilate_l_pupil", FapUnit::IRISD, FapDirection::Bidirectional, Motion::Growing, 3, {3, 5}, {}, false, 1, -420, 420, -120, 120},
    {30, "dilate_r_pupil", "dilate_r_pupil", FapUnit::IRISD, FapDirection::Bidirectional, Motion::Growing, 3, {3, 6}, {}, false, 1, -420, 420, -120, 120},
    {31, "raise_l_i_eyebrow", "raise_l_i_eyebrow", FapUnit::ENS, FapDirection::Bidirectional, Motion::Up, 4, {4, 1}, {}, false, 2, -900, 900, -360, 360},
    {32, "raise_r_i_eyebrow", "raise_r_i_eyebrow", FapUnit::ENS, FapDirection::Bidirectional, Motion::Up, 4, {4, 2}, {}, false, 2, -900, 900, -360, 360},
    {33, "raise_l_m_eyebrow", "raise_l_m_eyebrow", FapUnit::ENS, FapDirection::Bidirectional, Motion::Up, 4, {4, 3}, {}, false, 2, -900, 900, -360, 360},
    {34, "raise_r_m_eyebrow", "raise_r_m_eyebrow", FapUnit::ENS, FapDirection::Bidirectional, Motion::Up, 4, {4, 4}, {}, false, 2, -900, 900, -360, 360},
    {35, "raise_l_o_eyebrow", "raise_l_o_eyebrow", FapUnit::ENS, FapDirection::Bidirectional, Motion::Up, 4, {4, 5}, {}, false, 2, -900, 900, -360, 360},
    {36, "raise_r_o_eyebrow", "raise_r_o_eyebrow", FapUnit::ENS, FapDirection::Bidirectional, Motion::Up, 4, {4, 6}, {}, false, 2, -900, 900, -360, 360},
    {37, "squeeze_l_eyebrow", "squeeze_l_eyebrow", FapUnit::ES, FapDirection::Bidirectional, Motion::Right, 4, {4, 1}, {}, false, 1, -900, 900, -300, 300},
    {38, "squeeze_r_eyebrow", "squeeze_r_eyebrow", FapUnit::ES, FapDirection::Bidirectional, Motion::Left, 4, {4, 2}, {}, false, 1, -900, 900, -300, 300},
    {39, "puff_l_cheek", "puff_l_cheek", FapUnit::ES, FapDirection::Bidirectional, Motion::Left, 5, {5, 1}, {}, false, 2, -900, 900, -300, 300},
    {40, "puff_r_cheek", "puff_r_cheek", FapUnit::ES, FapDirection::Bidirectional, Motion::Right, 5, {5, 2}, {}, false, 2, -900, 900, -300, 300},
    {41, "lift_l_cheek", "lift_l_cheek", FapUnit::ENS, FapDirection::Unidirectional, Motion::Up, 5, {5, 3}, {}, false, 2, -600, 600, -180, 180},
    {42, "lift_r_cheek", "lift_r_cheek", FapUnit::ENS, FapDirection::Unidirectional, Motion::Up, 5, {5, 4}, {}, false, 2, -600, 600, -180, 180},
    {43, "shift_tongue_tip", "shift_tongue_tip", FapUnit::MW, FapDirection::Bidirectional, Motion::Right, 6, {6, 1}, {}, false, 1, -1080, 1080, -420, 420},
    {44, "raise_tongue_tip", "raise_tongue_tip", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 6, {6, 1}, {}, false, 1, -1080, 1080, -420, 420},
    {45, "thrust_tongue_tip", "thrust_tongue_tip", FapUnit::MW, FapDirection::Bidirectional, Motion::Forward, 6, {6, 1}, {}, false, 1, -1080, 1080, -420, 420},
    {46, "raise_tongue", "raise_tongue", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 6, {6, 2}, {}, false, 1, -1080, 1080, -420, 420},
    {47, "tongue_roll", "tongue_roll", FapUnit::AU, FapDirection::Unidirectional, Motion::ConcaveUpward, 6, {6, 3}, {6, 4}, false, 512, -1080, 1080, -420, 420},
    {48, "head_pitch", "head_pitch", FapUnit::AU, FapDirection::Bidirectional, Motion::Down, 7, {7, 1}, {}, true, 170, -1860, 1860, -600, 600},
    {49, "head_yaw", "head_yaw", FapUnit::AU, FapDirection::Bidirectional, Motion::Left, 7, {7, 1}, {}, true, 170, -1860, 1860, -600, 600},
    {50, "head_roll", "head_roll", FapUnit::AU, FapDirection::Bidirectional, Motion::Right, 7, {7, 1}, {}, true, 170, -1860, 1860, -600, 600},
    {51, "lower_t_midlip_o", "lower_t_midlip_o", FapUnit::MNS, FapDirection::Bidirectional, Motion::Down, 8, {8, 1}, {}, false, 2, -600, 600, -180, 180},
    {52, "raise_b_midlip_o", "raise_b_midlip_o", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 8, {8, 2}, {}, false, 2, -1860, 1860, -600, 600},
    {53, "stretch_l_cornerlip_o", "stretch_l_cornerlip", FapUnit::MW, FapDirection::Bidirectional, Motion::Left, 8, {8, 3}, {}, false, 2, -600, 600, -180, 180},
    {54, "stretch_r_cornerlip_o", "stretch_r_cornerlip", FapUnit::MW, FapDirection::Bidirectional, Motion::Right, 8, {8, 4}, {}, false, 2, -600, 600, -180, 180},
    {55, "lower_t_lip_lm_o", "lower_t_lip_lm_o", FapUnit::MNS, FapDirection::Bidirectional, Motion::Down, 8, {8, 5}, {}, false, 2, -600, 600, -180, 180},
    {56, "lower_t_lip_rm_o", "lower_t_lip_rm_o", FapUnit::MNS, FapDirection::Bidirectional, Motion::Down, 8, {8, 6}, {}, false, 2, -600, 600, -180, 180},
    {57, "raise_b_lip_lm_o", "raise_b_lip_lm_o", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 8, {8, 7}, {}, false, 2, -1860, 1860, -600, 600},
    {58, "raise_b_lip_rm_o", "raise_b_lip_rm_o", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 8, {8, 8}, {}, false, 2, -1860, 1860, -600, 600},
    {59, "raise_l_cornerlip_o", "raise_l_cornerlip_o", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 8, {8, 3}, {}, false, 2, -600, 600, -180, 180},
    {60, "raise_r_cornerlip_o", "raise_r_cornerlip_o", FapUnit::MNS, FapDirection::Bidirectional, Motion::Up, 8, {8, 4}, {}, false, 2, -600, 600, -180, 180},
    {61, "stretch_l_nose", "stretch_l_nose", FapUnit::ENS, FapDirection::Bidirectional, Motion::Left, 9, {9, 1}, {}, false, 1, -540, 540, -120, 120},
    {62, "stretch_r_nose", "stretch_r_nose", FapUnit::ENS, FapDirection::Bidirectional, Motion::Right, 9, {9, 2}, {}, false, 1, -540, 540, -120, 120},
    {63, "raise_nose", "raise_nose", FapUnit::ENS, FapDirection::Bidirectional, Motion::Up, 9, {9, 3}, {}, false, 1, -680, 680, -180, 180},
    {64, "bend_nose", "bend_nose", FapUnit::ENS, FapDirection::Bidirectional, Motion::Right, 9, {9, 3}, {}, false, 1, -900, 900, -180, 180},
    {65, "raise_l_ear", "raise_l_ear", FapUnit::ENS, FapDirection::Bidirectional, Motion::Up, 10, {10, 1}, {}, false, 1, -900, 900, -240, 240},
    {66, "raise_r_ear", "raise_r_ear", FapUnit::ENS, FapDirection::Bidirectional, Motion::Up, 10, {10, 2}, {}, false, 1, -900, 900, -240, 240},
    {67, "pull_l_ear", "pull_l_ear", FapUnit::ENS, FapDirection::Bidirectional, Motion::Left, 10, {10, 3}, {}, false, 1, -900, 900, -300, 300},
    {68, "pull_r_ear", "pull_r_ear", FapUnit::ENS, FapDirection::Bidirectional, Motion::Right, 10, {10, 4}, {}, false, 1, -900, 900, -300, 300},
}};

struct FapGroupInfo {
  std::uint8_t group;
  std::uint8_t first_fap, last_fap;
  std::string_view contents;
  constexpr int size() const { return last_fap - first_fap + 1; }
};

// The ten FAP groups, each the contiguous FAP range that one fap_group_mask covers (VisageSDK's
// mask layout {0,2,18,30,38,42,47,50,60,64,68}).
inline constexpr std::array<FapGroupInfo, 10> kFapGroups{{
    {1, 1, 2, "viseme, expression"},
    {2, 3, 18, "jaw, chin, inner lip, lip corners, mid-lip"},
    {3, 19, 30, "eyelids, eyeballs, pupils"},
    {4, 31, 38, "eyebrows"},
    {5, 39, 42, "cheeks"},
    {6, 43, 47, "tongue"},
    {7, 48, 50, "head rotation"},
    {8, 51, 60, "outer lip"},
    {9, 61, 64, "nose"},
    {10, 65, 68, "ears"},
}};

// fap_mask_type of an intra plane (fba-bitstream.md §5). The two codes with a mask follow the
// order of Abrantes & Pereira 1999 (conflict C4, decision F5).
enum class FapMaskType : std::uint8_t {
  None = 0,         // no FAP of the group is coded
  Retain = 1,       // a mask follows; uncoded FAPs keep their previous value
  Interpolate = 2,  // a mask follows; uncoded FAPs are interpolated by the decoder
  All = 3,          // every FAP of the group is coded
};

// Width of fba_object_coding_type in the intra plane header: 1 bit as VisageSDK ("changed from
// 2 to 1 -edp"); the version-1 text may have 2 (conflict C1, decision F1).
inline constexpr int kFbaObjectCodingTypeBits = 1;

// Ranges of the FAP 1 and FAP 2 sub-fields (fap-semantics.md §6, data/viseme_expression_coding.csv).
inline constexpr int kVisemeSelectMax = 14;
inline constexpr int kExpressionSelectMax = 6;
inline constexpr int kBlendMax = 63;  // viseme_blend and expression_intensity1/2

// The entry of FAP `number`, or nullptr outside 1..68.
constexpr const FapInfo* fap_info(int number) {
  return number >= 1 && number <= kFapCount ? &kFapTable[std::size_t(number - 1)] : nullptr;
}

enum class FapNaming : std::uint8_t { Iso, Bifs };

// The FAP of this name, or nullptr. Text readers accept both namings, but "stretch_l_cornerlip"
// and "stretch_r_cornerlip" are FAPs 6/7 in 14496-2 and the BIFS names of FAPs 53/54, so the
// name is looked up in `preferred` first, then in the other naming (decision F7).
const FapInfo* find_fap(std::string_view name, FapNaming preferred = FapNaming::Iso);

std::string_view fapu_name(FapUnit unit);  // "MNS", …; "" for None

namespace detail {
using systems::detail::precondition_failed;

constexpr bool fap_table_consistent() {
  for (std::size_t i = 0; i < kFapTable.size(); ++i) {
    const FapInfo& fap = kFapTable[i];
    if (fap.number != i + 1) return false;
    const FapGroupInfo& group = kFapGroups[fap.group - 1];
    if (fap.number < group.first_fap || fap.number > group.last_fap) return false;
    if ((fap.direction == FapDirection::HighLevel) != (fap.number < kFirstLowLevelFap)) return false;
    if (fap.i_min > 0 || fap.p_min > 0 || fap.i_max < 0 || fap.p_max < 0) return false;
    if (fap.quant_step == 0) return false;
  }
  int next = 1;
  for (std::size_t g = 0; g < kFapGroups.size(); ++g) {
    if (kFapGroups[g].group != g + 1 || kFapGroups[g].first_fap != next) return false;
    next = kFapGroups[g].last_fap + 1;
  }
  return next == kFapCount + 1;
}
}  // namespace detail
static_assert(detail::fap_table_consistent(), "kFapTable: numbers 1..68 in order, each inside its group");

}  // namespace m4f::visual
