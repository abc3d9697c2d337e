// The 84 MPEG-4 feature points, labels group.index in groups 2..11: the feature point figure of
// ISO/IEC 14496-2's face and body animation annex (text not available). Source:
// ../shared/spec/fap-semantics.md §5, data/feature_points.csv and
// data/feature_point_group_sizes.csv (VisageSDK FDP.cpp group sizes [high]; the descriptions
// are paraphrases, [low] to [high] per point as the CSV says).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace m4f::visual {

// A feature point label such as 3.5 (group 3, index 5). {0, 0} means "none".
struct FeaturePointId {
  std::uint8_t group = 0;
  std::uint8_t index = 0;

  constexpr bool none() const { return group == 0; }
  bool operator==(const FeaturePointId&) const = default;
  std::string label() const;  // "3.5"
};

struct FeaturePointInfo {
  FeaturePointId id;
  std::string_view description;
  bool moved_by_faps;  // false: a definition-only point (calibration, FaceDefTables)
};

struct FeaturePointGroup {
  std::uint8_t group;
  std::uint8_t count;
  std::string_view region;
};

inline constexpr std::size_t kFeaturePointCount = 84;

// Points per group; there is no group 1 (VisageSDK's extra group 12 is not standard).
inline constexpr std::array<FeaturePointGroup, 10> kFeaturePointGroups{{
    {2, 14, "chin, jaw, inner lip"},
    {3, 14, "eyes, eyelids"},
    {4, 6, "eyebrows"},
    {5, 4, "cheeks"},
    {6, 4, "tongue"},
    {7, 1, "head rotation centre (top of spine)"},
    {8, 10, "outer lip"},
    {9, 15, "nose, teeth"},
    {10, 10, "ears"},
    {11, 6, "hair, skull"},
}};

// In label order (2.1 … 2.14, 3.1 … 11.6), the order FDP.featurePointsCoord lists them in
// (face-nodes.md §5, [low]).
inline constexpr std::array<FeaturePointInfo, kFeaturePointCount> kFeaturePoints{{
    {{2, 1}, "bottom of the chin", true},
    {{2, 2}, "middle point of inner upper-lip contour", true},
    {{2, 3}, "middle point of inner lower-lip contour", true},
    {{2, 4}, "left corner of inner lip contour", true},
    {{2, 5}, "right corner of inner lip contour", true},
    {{2, 6}, "inner upper lip, midpoint between 2.2 and 2.4", true},
    {{2, 7}, "inner upper lip, midpoint between 2.2 and 2.5", true},
    {{2, 8}, "inner lower lip, midpoint between 2.3 and 2.4", true},
    {{2, 9}, "inner lower lip, midpoint between 2.3 and 2.5", true},
    {{2, 10}, "chin boss", true},
    {{2, 11}, "chin, left corner", false},
    {{2, 12}, "chin, right corner", false},
    {{2, 13}, "left corner of jaw bone", false},
    {{2, 14}, "right corner of jaw bone", false},
    {{3, 1}, "centre of upper inner left eyelid", true},
    {{3, 2}, "centre of upper inner right eyelid", true},
    {{3, 3}, "centre of lower inner left eyelid", true},
    {{3, 4}, "centre of lower inner right eyelid", true},
    {{3, 5}, "centre of the pupil of the left eye", true},
    {{3, 6}, "centre of the pupil of the right eye", true},
    {{3, 7}, "left corner of left eye (outer)", false},
    {{3, 8}, "left corner of right eye (inner)", false},
    {{3, 9}, "centre of lower outer left eyelid", false},
    {{3, 10}, "centre of lower outer right eyelid", false},
    {{3, 11}, "right corner of left eye (inner)", false},
    {{3, 12}, "right corner of right eye (outer)", false},
    {{3, 13}, "centre of upper outer left eyelid", false},
    {{3, 14}, "centre of upper outer right eyelid", false},
    {{4, 1}, "inner end of left eyebrow (its right corner)", true},
    {{4, 2}, "inner end of right eyebrow (its left corner)", true},
    {{4, 3}, "uppermost (middle) point of left eyebrow", true},
    {{4, 4}, "uppermost (middle) point of right eyebrow", true},
    {{4, 5}, "outer end of left eyebrow (its left corner)", true},
    {{4, 6}, "outer end of right eyebrow (its right corner)", true},
    {{5, 1}, "centre of left cheek", true},
    {{5, 2}, "centre of right cheek", true},
    {{5, 3}, "left cheek bone", true},
    {{5, 4}, "right cheek bone", true},
    {{6, 1}, "tip of the tongue", true},
    {{6, 2}, "centre of the tongue body", true},
    {{6, 3}, "left border of the tongue", true},
    {{6, 4}, "right border of the tongue", true},
    {{7, 1}, "top of spine = centre of head rotation", true},
    {{8, 1}, "middle point of outer upper-lip contour", true},
    {{8, 2}, "middle point of outer lower-lip contour", true},
    {{8, 3}, "left corner of outer lip contour", true},
    {{8, 4}, "right corner of outer lip contour", true},
    {{8, 5}, "outer upper lip, midpoint between 8.3 and 8.1", true},
    {{8, 6}, "outer upper lip, midpoint between 8.4 and 8.1", true},
    {{8, 7}, "outer lower lip, midpoint between 8.3 and 8.2", true},
    {{8, 8}, "outer lower lip, midpoint between 8.4 and 8.2", true},
    {{8, 9}, "right high point of the Cupid's bow", false},
    {{8, 10}, "left high point of the Cupid's bow", false},
    {{9, 1}, "left nostril border", true},
    {{9, 2}, "right nostril border", true},
    {{9, 3}, "nose tip", true},
    {{9, 4}, "bottom right edge of nose", false},
    {{9, 5}, "bottom left edge of nose", false},
    {{9, 6}, "right upper edge of nose bone", false},
    {{9, 7}, "left upper edge of nose bone", false},
    {{9, 8}, "top of the upper teeth", false},
    {{9, 9}, "bottom of the lower teeth", false},
    {{9, 10}, "bottom of the upper teeth", false},
    {{9, 11}, "top of the lower teeth", false},
    {{9, 12}, "middle lower edge of nose bone (nose bump)", false},
    {{9, 13}, "left lower edge of nose bone", false},
    {{9, 14}, "right lower edge of nose bone", false},
    {{9, 15}, "bottom middle edge of nose", false},
    {{10, 1}, "top of left ear", true},
    {{10, 2}, "top of right ear", true},
    {{10, 3}, "back of left ear", true},
    {{10, 4}, "back of right ear", true},
    {{10, 5}, "bottom of left ear lobe", false},
    {{10, 6}, "bottom of right ear lobe", false},
    {{10, 7}, "lower contact point between left lobe and face", false},
    {{10, 8}, "lower contact point between right lobe and face", false},
    {{10, 9}, "upper contact point between left ear and face", false},
    {{10, 10}, "upper contact point between right ear and face", false},
    {{11, 1}, "middle border between hair and forehead", false},
    {{11, 2}, "right border between hair and forehead", false},
    {{11, 3}, "left border between hair and forehead", false},
    {{11, 4}, "top of skull", false},
    {{11, 5}, "hair thickness over 11.4", false},
    {{11, 6}, "back of skull", false},
}};

// The position of a point in kFeaturePoints, or nullopt for a label the standard does not define.
constexpr std::optional<std::size_t> feature_point_index(FeaturePointId id) {
  std::size_t first = 0;
  for (const auto& group : kFeaturePointGroups) {
    if (group.group == id.group) {
      if (id.index < 1 || id.index > group.count) return std::nullopt;
      return first + id.index - 1;
    }
    first += group.count;
  }
  return std::nullopt;
}

// "3.5" → {3, 5}; nullopt unless the text is exactly a defined label.
std::optional<FeaturePointId> parse_feature_point(std::string_view label);

namespace detail {
constexpr bool feature_points_in_label_order() {
  std::size_t at = 0;
  for (const auto& group : kFeaturePointGroups) {
    for (std::uint8_t index = 1; index <= group.count; ++index, ++at) {
      if (at >= kFeaturePoints.size() || !(kFeaturePoints[at].id == FeaturePointId{group.group, index})) return false;
    }
  }
  return at == kFeaturePoints.size();
}
}  // namespace detail
static_assert(detail::feature_points_in_label_order(), "kFeaturePoints must list every group's points in order");

}  // namespace m4f::visual
