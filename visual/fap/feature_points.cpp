#include "visual/fap/feature_points.hpp"

#include <charconv>

#include <fmt/format.h>

namespace m4f::visual {

std::string FeaturePointId::label() const { return fmt::format("{}.{}", group, index); }

std::optional<FeaturePointId> parse_feature_point(std::string_view label) {
  const auto dot = label.find('.');
  if (dot == std::string_view::npos) return std::nullopt;
  unsigned group = 0, index = 0;
  const char* end = label.data() + label.size();
  const auto g = std::from_chars(label.data(), label.data() + dot, group);
  const auto i = std::from_chars(label.data() + dot + 1, end, index);
  if (g.ec != std::errc{} || g.ptr != label.data() + dot || i.ec != std::errc{} || i.ptr != end) return std::nullopt;
  if (group > 255 || index > 255) return std::nullopt;
  const FeaturePointId id{std::uint8_t(group), std::uint8_t(index)};
  if (!feature_point_index(id)) return std::nullopt;
  return id;
}

}  // namespace m4f::visual
