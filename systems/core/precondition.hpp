// Misuse of the library's API by our own code (never a file's fault): the message goes to stderr
// and the process aborts. Bad input is reported through Result instead.
#pragma once

#include <string_view>

namespace m4f::systems::detail {

[[noreturn]] void precondition_failed(std::string_view message);

}  // namespace m4f::systems::detail
