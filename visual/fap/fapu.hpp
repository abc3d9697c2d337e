// Face animation parameter units from the feature points of the neutral face: the FAPU table of
// ISO/IEC 14496-2's face and body animation annex (text not available). Source:
// ../shared/spec/fap-semantics.md §4 and data/fapu.csv (VisageSDK FDP::setNormFactors, cal3d
// Mpeg4FDP calculate_FAPU). The pairs are [high], ENS0's [medium-high]; the fallback pairs are
// decision F6.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "bifs/scene/field_value.hpp"
#include "systems/core/result.hpp"
#include "visual/fap/fap_table.hpp"
#include "visual/fap/feature_points.hpp"

namespace m4f::visual {

// Each distance unit is its base distance on the neutral face / 1024.
inline constexpr double kFapuDivisor = 1024.0;
// AU is no distance: 1e-5 rad, whatever the face.
inline constexpr double kAngleUnit = 1e-5;

// Model units per FAP unit; a displacement is FAP value × unit, a rotation FAP value × au rad.
struct FapuValues {
  double irisd = 0, es = 0, ens = 0, mns = 0, mw = 0;
  double au = kAngleUnit;

  // precondition: unit is not None
  double of(FapUnit unit) const;
};

// Positions of (some of) the 84 feature points, by label.
class FeaturePointSet {
 public:
  // precondition: the label is one of the 84 (feature_point_index)
  void set(FeaturePointId point, bifs::Vec3f position);
  const std::optional<bifs::Vec3f>& get(FeaturePointId point) const;

 private:
  std::array<std::optional<bifs::Vec3f>, kFeaturePointCount> points_;
};

enum class Axis : std::uint8_t { X, Y };

// How one base distance was measured: |from − to| along `axis`.
struct FapuMeasurement {
  FapUnit unit = FapUnit::None;
  FeaturePointId from, to;
  Axis axis = Axis::X;
  double base = 0;        // IRISD0, ES0, ENS0, MNS0 or MW0, in model units
  bool fallback = false;  // the standard's pair was missing; an approximation was used
};

struct FapuComputation {
  FapuValues fapu;
  std::array<FapuMeasurement, 5> measurements;  // IRISD, ES, ENS, MNS, MW
};

// Measures each base distance on the first pair whose two points are present: the standard's
// pair, then the approximations other implementations use. Invalid when a unit has no pair, or
// its distance is zero or not finite.
systems::Result<FapuComputation> compute_fapu(const FeaturePointSet& points);

}  // namespace m4f::visual
