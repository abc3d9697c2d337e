// `m4face scene --commands` against GPAC's own dump (dump.bt) of every corpus scene, token for
// token, numbers compared to the precision GPAC prints (%g: 6 significant digits). Prints
// `corpus scene dump: N passed, M failed`. A scene that fails must be listed, with its reason,
// in conformance/known-failures.txt, and a listed scene that passes must be taken off the list.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "tests/support/corpus.hpp"

namespace m4f::test {
namespace {

namespace fs = std::filesystem;

std::string run_dump(const fs::path& mp4) {
  return command_output(std::string(M4FACE_BINARY) + " scene --commands '" + mp4.string() + "' 2>/dev/null");
}

// BT tokens: quoted strings whole, brackets and braces alone, other runs of non-blank characters.
std::vector<std::string> tokens(const std::string& text) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
    } else if (c == '"') {
      std::size_t j = i + 1;
      while (j < text.size() && text[j] != '"') j += text[j] == '\\' ? 2 : 1;
      out.push_back(text.substr(i, j + 1 - i));
      i = j + 1;
    } else if (c == '[' || c == ']' || c == '{' || c == '}') {
      out.emplace_back(1, c);
      ++i;
    } else {
      std::size_t j = i;
      while (j < text.size() && !std::isspace(static_cast<unsigned char>(text[j])) && text[j] != '[' && text[j] != ']' &&
             text[j] != '{' && text[j] != '}' && text[j] != '"')
        ++j;
      out.push_back(text.substr(i, j - i));
      i = j;
    }
  }
  return out;
}

bool same_token(const std::string& a, const std::string& b) {
  if (a == b) return true;
  char* end_a = nullptr;
  char* end_b = nullptr;
  const double x = std::strtod(a.c_str(), &end_a);
  const double y = std::strtod(b.c_str(), &end_b);
  if (*end_a != '\0' || *end_b != '\0' || a.empty() || b.empty()) return false;
  return std::fabs(x - y) <= 1e-5 * std::max({1.0, std::fabs(x), std::fabs(y)});
}

// Empty when equal, else where the first difference is.
std::string compare(const std::string& ours, const std::string& gpac) {
  const auto a = tokens(ours);
  const auto b = tokens(gpac);
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (!same_token(a[i], b[i])) {
      return "token " + std::to_string(i) + ": ours '" + a[i].substr(0, 60) + "', GPAC '" + b[i].substr(0, 60) + "'";
    }
  }
  if (a.size() != b.size()) return "ours has " + std::to_string(a.size()) + " tokens, GPAC " + std::to_string(b.size());
  return {};
}

TEST(CorpusDump, EverySceneMatchesGpac) {
  M4F_REQUIRE_CORPUS(root);
  check_corpus_scenes(root, "dump.bt", fs::path(M4FACE_SOURCE_ROOT) / "conformance/known-failures.txt",
                      "corpus scene dump", [](const fs::path& scene) {
                        return compare(run_dump(scene / "scene.mp4"), file_text(scene / "dump.bt"));
                      });
}

}  // namespace
}  // namespace m4f::test
