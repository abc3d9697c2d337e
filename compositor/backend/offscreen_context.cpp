#include "compositor/backend/offscreen_context.hpp"

#include <fmt/format.h>

#include "compositor/backend/null_context.hpp"
#include "compositor/backend/osmesa_context.hpp"
#include "systems/core/precondition.hpp"

namespace m4f::compositor {

using systems::Errc;
using systems::Error;
using systems::make_error;

systems::Result<void> check_offscreen_size(std::uint32_t width, std::uint32_t height) {
  if (width == 0 || height == 0)
    return make_error(Errc::Invalid, fmt::format("offscreen size {}x{} has a zero side", width, height),
                      Error::kNoOffset, "compositor/backend");
  if (width > kMaxOffscreenSide || height > kMaxOffscreenSide)
    return make_error(Errc::LimitExceeded,
                      fmt::format("offscreen size {}x{} is larger than {}x{}", width, height,
                                  kMaxOffscreenSide, kMaxOffscreenSide),
                      Error::kNoOffset, "compositor/backend");
  return {};
}

systems::Result<std::unique_ptr<OffscreenContext>> create_offscreen_context(const OffscreenOptions& options) {
  switch (options.backend) {
    case Backend::OsMesa: return create_osmesa_context(options.width, options.height);
    case Backend::Null: return create_null_context(options.width, options.height);
  }
  systems::detail::precondition_failed("unknown offscreen backend");
}

}  // namespace m4f::compositor
