#include "visual/face/face_expressions.hpp"

#include <initializer_list>

#include "systems/core/precondition.hpp"

namespace m4f::visual::face {

namespace {

using Set = std::initializer_list<std::pair<int, float>>;

FapValues make(Set faps) {
  FapValues values{};
  for (const auto& [fap, value] : faps) values[std::size_t(fap)] = value;
  return values;
}

// Lip FAPs are in MNS (vertical) and MW (corners) units, jaw in MNS, brows and cheeks in ENS,
// eyelids in IRISD; each set is the viseme's articulation or the expression at its apex.
const std::array<FapValues, kVisemeSelectMax + 1>& visemes() {
  static const std::array<FapValues, kVisemeSelectMax + 1> table{
      make({}),
      // PP: lips pressed together, jaw closed
      make({{4, 60}, {5, 60}, {51, 40}, {52, 40}, {6, -40}, {7, -40}, {53, -40}, {54, -40}}),
      // FF: the lower lip tucked under the upper teeth
      make({{3, 150}, {5, 380}, {52, 300}, {16, -350}, {4, -200}, {51, -150}, {8, -150}, {9, -150}}),
      // TH: the tongue tip between the teeth
      make({{3, 260}, {45, 300}, {44, 200}, {4, -80}, {51, -80}, {5, -120}, {52, -120}}),
      // DD: tongue tip on the ridge behind the upper teeth
      make({{3, 260}, {44, 450}, {45, 150}, {6, 60}, {7, 60}, {53, 60}, {54, 60}}),
      // kk: the tongue body raised to the soft palate
      make({{3, 330}, {46, 300}, {6, 50}, {7, 50}, {53, 50}, {54, 50}}),
      // CH: lips rounded and pushed forward, teeth close
      make({{3, 160}, {16, 300}, {17, 300}, {6, -150}, {7, -150}, {53, -150}, {54, -150}, {4, -120}, {5, -120},
            {51, -150}, {52, -150}}),
      // SS: teeth almost together, lips spread
      make({{3, 80}, {6, 150}, {7, 150}, {53, 150}, {54, 150}, {4, -100}, {5, -120}, {51, -100}, {52, -120}}),
      // nn: tongue tip up, jaw a little open
      make({{3, 240}, {44, 420}, {6, 40}, {7, 40}, {53, 40}, {54, 40}}),
      // RR: lips slightly rounded and forward
      make({{3, 200}, {16, 150}, {17, 150}, {6, -100}, {7, -100}, {53, -100}, {54, -100}, {44, 150}, {4, -60}, {5, -60}}),
      // aa: jaw wide open, the upper lip lifted off the upper teeth
      make({{3, 700}, {4, -200}, {51, -160}, {8, -120}, {9, -120}, {5, -100}, {52, -100}, {6, 50}, {7, 50}, {53, 50},
            {54, 50}}),
      // E: jaw half open, lips spread
      make({{3, 380}, {6, 150}, {7, 150}, {53, 150}, {54, 150}, {4, -100}, {51, -100}, {12, 50}, {13, 50}}),
      // ih: jaw a little open, lips spread wide
      make({{3, 250}, {6, 220}, {7, 220}, {53, 220}, {54, 220}, {12, 60}, {13, 60}, {59, 60}, {60, 60}, {4, -80},
            {5, -80}}),
      // oh: jaw open, lips rounded
      make({{3, 520}, {6, -180}, {7, -180}, {53, -180}, {54, -180}, {16, 150}, {17, 150}, {4, -60}, {51, -60}}),
      // ou: lips tightly rounded and protruded
      make({{3, 220}, {6, -300}, {7, -300}, {53, -300}, {54, -300}, {16, 350}, {17, 350}, {4, -80}, {5, -80}, {51, -60},
            {52, -60}}),
  };
  return table;
}

const std::array<FapValues, kExpressionSelectMax + 1>& expressions() {
  static const std::array<FapValues, kExpressionSelectMax + 1> table{
      make({}),
      // joy: lip corners up and back, the upper lip lifted off the teeth, cheeks raised, lower
      // lids pushed up into a squint, mouth a little open
      make({{3, 200}, {4, -140}, {51, -120}, {8, -100}, {9, -100}, {5, -150}, {52, -150}, {6, 200}, {7, 200}, {53, 200},
            {54, 200}, {12, 420}, {13, 420}, {59, 420}, {60, 420}, {41, 380}, {42, 380}, {39, 80}, {40, 80}, {21, 380},
            {22, 380}, {19, 150}, {20, 150}}),
      // sadness: inner brows up, outer brows down, upper lids drooping, lip corners down, chin up
      make({{31, 250}, {32, 250}, {33, 60}, {34, 60}, {35, -120}, {36, -120}, {37, 80}, {38, 80}, {19, 300}, {20, 300},
            {12, -200}, {13, -200}, {59, -200}, {60, -200}, {5, 100}, {52, 100}, {18, 150}, {25, 6000}, {26, 6000},
            {48, 3000}}),
      // anger: brows down and drawn together, glaring lids, lips pressed, nostrils flared
      make({{31, -250}, {32, -250}, {33, -180}, {34, -180}, {35, -60}, {36, -60}, {37, 120}, {38, 120}, {19, -150},
            {20, -150}, {21, 200}, {22, 200}, {4, 100}, {51, 100}, {5, 120}, {52, 120}, {6, -60}, {7, -60}, {53, -60},
            {54, -60}, {12, -60}, {13, -60}, {61, 40}, {62, 40}}),
      // fear: brows raised and drawn together, eyes wide, mouth open with the lips stretched
      make({{31, 280}, {32, 280}, {33, 160}, {34, 160}, {35, 60}, {36, 60}, {37, 80}, {38, 80}, {19, -300},
            {20, -300}, {21, -100}, {22, -100}, {3, 300}, {6, 150}, {7, 150}, {53, 150}, {54, 150}, {12, -150},
            {13, -150}, {59, -150}, {60, -150}, {5, -100}, {52, -100}}),
      // disgust: upper lip raised, nose wrinkled, brows lowered, lower lids up, cheeks raised
      make({{4, -300}, {8, -240}, {9, -240}, {51, -280}, {55, -220}, {56, -220}, {63, 120}, {61, 80}, {62, 80},
            {31, -120}, {32, -120}, {33, -80}, {34, -80}, {37, 40}, {38, 40}, {19, 150}, {20, 150}, {21, 250},
            {22, 250}, {41, 250}, {42, 250}, {12, -80}, {13, -80}, {5, 100}, {52, 100}, {16, 100}, {18, 200}}),
      // surprise: brows high, eyes wide open, jaw dropped
      make({{31, 300}, {32, 300}, {33, 330}, {34, 330}, {35, 250}, {36, 250}, {19, -350}, {20, -350}, {21, -100},
            {22, -100}, {3, 480}, {6, -80}, {7, -80}, {53, -80}, {54, -80}, {5, -50}, {52, -50}}),
  };
  return table;
}

void add_scaled(FapValues& sum, const FapValues& set, float scale) {
  if (scale == 0) return;
  for (std::size_t f = kFirstLowLevelFap; f < sum.size(); ++f) sum[f] += set[f] * scale;
}

}  // namespace

FapValues viseme_faps(int code) {
  if (code < 0 || code > kVisemeSelectMax) systems::detail::precondition_failed("viseme_faps: code out of range");
  return visemes()[std::size_t(code)];
}

FapValues expression_faps(int code) {
  if (code < 0 || code > kExpressionSelectMax) systems::detail::precondition_failed("expression_faps: code out of range");
  return expressions()[std::size_t(code)];
}

const FapValues& HighLevelSets::viseme(int code) const {
  if (code < 0 || code > kVisemeSelectMax) systems::detail::precondition_failed("HighLevelSets::viseme: code out of range");
  const auto& defined = visemes_[std::size_t(code)];
  return defined ? *defined : visemes()[std::size_t(code)];
}

const FapValues& HighLevelSets::expression(int code) const {
  if (code < 0 || code > kExpressionSelectMax) {
    systems::detail::precondition_failed("HighLevelSets::expression: code out of range");
  }
  const auto& defined = expressions_[std::size_t(code)];
  return defined ? *defined : expressions()[std::size_t(code)];
}

void HighLevelSets::define_viseme(int code, const FapValues& faps) {
  if (code < 0 || code > kVisemeSelectMax) systems::detail::precondition_failed("define_viseme: code out of range");
  visemes_[std::size_t(code)] = faps;
}

void HighLevelSets::define_expression(int code, const FapValues& faps) {
  if (code < 0 || code > kExpressionSelectMax) systems::detail::precondition_failed("define_expression: code out of range");
  expressions_[std::size_t(code)] = faps;
}

FapValues HighLevelSets::blend(const VisemeParams& v) const {
  FapValues sum{};
  const float share = float(v.blend) / kBlendMax;
  add_scaled(sum, viseme(v.select1), share);
  add_scaled(sum, viseme(v.select2), 1 - share);
  return sum;
}

FapValues HighLevelSets::blend(const ExpressionParams& e) const {
  FapValues sum{};
  add_scaled(sum, expression(e.select1), float(e.intensity1) / kBlendMax);
  add_scaled(sum, expression(e.select2), float(e.intensity2) / kBlendMax);
  return sum;
}

}  // namespace m4f::visual::face
