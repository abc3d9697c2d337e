#include "tests/support/corpus.hpp"

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace m4f::test {

std::optional<std::filesystem::path> corpus_root() {
  const char* value = std::getenv("M4FACE_CORPUS");
  if (value == nullptr || *value == '\0') return std::nullopt;
  return std::filesystem::path(value);
}

std::string command_output(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  std::array<char, 65536> buffer{};
  std::size_t got = 0;
  while ((got = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) out.append(buffer.data(), got);
  ::pclose(pipe);
  return out;
}

std::map<std::string, std::string> read_scene_list(const std::filesystem::path& file) {
  std::map<std::string, std::string> list;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto blank = line.find_first_of(" \t");
    list[line.substr(0, blank)] = blank == std::string::npos ? "" : line.substr(blank + 1);
  }
  return list;
}

}  // namespace m4f::test
