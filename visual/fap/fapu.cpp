#include "visual/fap/fapu.hpp"

#include <cmath>

#include <fmt/format.h>

namespace m4f::visual {

using systems::Errc;
using systems::make_error;

double FapuValues::of(FapUnit unit) const {
  switch (unit) {
    case FapUnit::IRISD: return irisd;
    case FapUnit::ES: return es;
    case FapUnit::ENS: return ens;
    case FapUnit::MNS: return mns;
    case FapUnit::MW: return mw;
    case FapUnit::AU: return au;
    case FapUnit::None: break;
  }
  detail::precondition_failed("FapuValues::of(FapUnit::None)");
}

void FeaturePointSet::set(FeaturePointId point, bifs::Vec3f position) {
  const auto index = feature_point_index(point);
  if (!index) detail::precondition_failed("FeaturePointSet::set with a label that is no feature point");
  points_[*index] = position;
}

const std::optional<bifs::Vec3f>& FeaturePointSet::get(FeaturePointId point) const {
  const auto index = feature_point_index(point);
  if (!index) detail::precondition_failed("FeaturePointSet::get with a label that is no feature point");
  return points_[*index];
}

namespace {

struct Pair {
  FeaturePointId from, to;
  Axis axis;
};

// Per unit, the standard's pair first (fap-semantics.md §4), then the approximations VisageSDK
// and cal3d use when it is missing (data/fapu.csv).
struct UnitPairs {
  FapUnit unit;
  const char* base_name;
  std::array<Pair, 3> pairs;
  std::size_t count;
};

constexpr std::array<UnitPairs, 5> kUnitPairs{{
    {FapUnit::IRISD, "IRISD0", {{{{3, 1}, {3, 3}, Axis::Y}, {{3, 2}, {3, 4}, Axis::Y}}}, 2},
    {FapUnit::ES, "ES0", {{{{3, 5}, {3, 6}, Axis::X}, {{3, 1}, {3, 2}, Axis::X}, {{3, 13}, {3, 14}, Axis::X}}}, 3},
    {FapUnit::ENS, "ENS0", {{{{3, 5}, {9, 15}, Axis::Y}, {{3, 11}, {9, 15}, Axis::Y}, {{3, 7}, {9, 15}, Axis::Y}}}, 3},
    {FapUnit::MNS, "MNS0", {{{{9, 15}, {2, 2}, Axis::Y}, {{9, 15}, {8, 3}, Axis::Y}}}, 2},
    {FapUnit::MW, "MW0", {{{{8, 3}, {8, 4}, Axis::X}}}, 1},
}};

double along(const bifs::Vec3f& v, Axis axis) { return axis == Axis::X ? v.x : v.y; }

std::string pair_list(const UnitPairs& unit) {
  std::string out;
  for (std::size_t i = 0; i < unit.count; ++i) {
    if (i > 0) out += ", ";
    out += unit.pairs[i].from.label() + "/" + unit.pairs[i].to.label();
  }
  return out;
}

}  // namespace

systems::Result<FapuComputation> compute_fapu(const FeaturePointSet& points) {
  FapuComputation result;
  for (std::size_t u = 0; u < kUnitPairs.size(); ++u) {
    const UnitPairs& unit = kUnitPairs[u];
    const Pair* chosen = nullptr;
    for (std::size_t i = 0; i < unit.count && chosen == nullptr; ++i) {
      if (points.get(unit.pairs[i].from) && points.get(unit.pairs[i].to)) chosen = &unit.pairs[i];
    }
    if (chosen == nullptr) {
      return make_error(Errc::Invalid, fmt::format("{} needs feature points {}; none of these pairs is present",
                                                   unit.base_name, pair_list(unit)));
    }
    const double base = std::fabs(along(*points.get(chosen->from), chosen->axis) - along(*points.get(chosen->to), chosen->axis));
    if (!std::isfinite(base) || base == 0) {
      return make_error(Errc::Invalid, fmt::format("{} from {} and {} is {}: a neutral face needs a positive distance",
                                                   unit.base_name, chosen->from.label(), chosen->to.label(), base));
    }
    result.measurements[u] = {unit.unit, chosen->from, chosen->to, chosen->axis, base, chosen != &unit.pairs[0]};
  }
  FapuValues& fapu = result.fapu;
  fapu.irisd = result.measurements[0].base / kFapuDivisor;
  fapu.es = result.measurements[1].base / kFapuDivisor;
  fapu.ens = result.measurements[2].base / kFapuDivisor;
  fapu.mns = result.measurements[3].base / kFapuDivisor;
  fapu.mw = result.measurements[4].base / kFapuDivisor;
  return result;
}

}  // namespace m4f::visual
