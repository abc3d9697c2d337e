#include "tests/support/corpus.hpp"

#include <cstdlib>

namespace m4f::test {

std::optional<std::filesystem::path> corpus_root() {
  const char* value = std::getenv("M4FACE_CORPUS");
  if (value == nullptr || *value == '\0') return std::nullopt;
  return std::filesystem::path(value);
}

}  // namespace m4f::test
