// The viseme and expression codes of FAP 1 and FAP 2: the viseme and facial expression tables of
// ISO/IEC 14496-2's face and body animation annex (text not available). Source:
// ../shared/spec/fap-semantics.md §6, data/visemes.csv and data/expressions.csv (VisageSDK
// FBAPs.h and Xface agree on both orders [high]; viseme 7 [medium]; the expression
// descriptions are paraphrases [medium]).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "visual/fap/fap_table.hpp"

namespace m4f::visual {

struct VisemeInfo {
  std::uint8_t code;  // viseme_select
  std::string_view label;
  std::string_view phonemes;
  std::string_view examples;
};

// Code 0 is "none" (the neutral face); codes 1..14 are the 14 visemes.
inline constexpr std::array<VisemeInfo, kVisemeSelectMax + 1> kVisemes{{
    {0, "none", "", ""},
    {1, "PP", "p b m", "put bed mill"},
    {2, "FF", "f v", "far voice"},
    {3, "TH", "T D", "think that"},
    {4, "DD", "t d", "tip doll"},
    {5, "kk", "k g", "call gas"},
    {6, "CH", "tS dZ S", "chair join she"},
    {7, "SS", "s z", "sir zeal"},
    {8, "nn", "n l", "lot not"},
    {9, "RR", "r", "red"},
    {10, "aa", "A:", "car"},
    {11, "E", "e", "bed"},
    {12, "ih", "I", "tip"},
    {13, "oh", "Q", "top"},
    {14, "ou", "U", "book"},
}};

struct ExpressionInfo {
  std::uint8_t code;  // expression_select
  std::string_view name;
  std::string_view description;
};

// Code 0 is neutral; codes 1..6 are the six expressions.
inline constexpr std::array<ExpressionInfo, kExpressionSelectMax + 1> kExpressions{{
    {0, "neutral", "no expression"},
    {1, "joy", "eyebrows relaxed; mouth open with corners pulled back toward the ears"},
    {2, "sadness", "inner eyebrows bent upward; eyes slightly closed; mouth relaxed"},
    {3, "anger", "inner eyebrows pulled down and together; eyes wide open; lips pressed together or opened to show teeth"},
    {4, "fear", "eyebrows raised and pulled together; inner eyebrows bent upward; eyes tense and alert"},
    {5, "disgust", "eyebrows and eyelids relaxed; upper lip raised and curled (often asymmetric)"},
    {6, "surprise", "eyebrows raised; upper eyelids wide open and lower relaxed; jaw opened"},
}};

namespace detail {
constexpr bool codes_in_order() {
  for (std::size_t i = 0; i < kVisemes.size(); ++i) {
    if (kVisemes[i].code != i) return false;
  }
  for (std::size_t i = 0; i < kExpressions.size(); ++i) {
    if (kExpressions[i].code != i) return false;
  }
  return true;
}
}  // namespace detail
static_assert(detail::codes_in_order(), "kVisemes and kExpressions are indexed by their code");

}  // namespace m4f::visual
