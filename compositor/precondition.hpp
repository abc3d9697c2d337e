// Misuse of the compositor's API by our own code aborts with a message (design card: errors).
#pragma once

#include <string_view>

namespace m4f::compositor::detail {

[[noreturn]] void precondition_failed(std::string_view message);

}  // namespace m4f::compositor::detail
