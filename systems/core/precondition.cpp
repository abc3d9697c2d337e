#include "systems/core/precondition.hpp"

#include <cstdio>
#include <cstdlib>

namespace m4f::systems::detail {

void precondition_failed(std::string_view message) {
  std::fprintf(stderr, "m4face: precondition failed: %.*s\n", int(message.size()), message.data());
  std::abort();
}

}  // namespace m4f::systems::detail
