#include "compositor/precondition.hpp"

#include <cstdio>
#include <cstdlib>

namespace m4f::compositor::detail {

void precondition_failed(std::string_view message) {
  std::fprintf(stderr, "m4face: precondition failed: %.*s\n", int(message.size()), message.data());
  std::abort();
}

}  // namespace m4f::compositor::detail
