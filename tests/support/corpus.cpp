#include "tests/support/corpus.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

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

std::string file_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void check_corpus_scenes(const std::filesystem::path& root, const std::string& gpac_file,
                         const std::filesystem::path& known_failures, const std::string& label,
                         const std::function<std::string(const std::filesystem::path&)>& difference) {
  const auto known = read_scene_list(known_failures);
  const std::string list = known_failures.filename().string();
  unsigned passed = 0, failed = 0;
  std::vector<std::string> unexpected, stale;
  for (const char* group : {"face", "testsuite"}) {
    std::set<std::filesystem::path> scenes;
    for (const auto& entry : std::filesystem::directory_iterator(root / "bifs" / group))
      if (std::filesystem::exists(entry.path() / gpac_file)) scenes.insert(entry.path());
    for (const auto& scene : scenes) {
      const std::string name = std::string(group) + "/" + scene.filename().string();
      const std::string found = difference(scene);
      const bool listed = known.count(name) != 0;
      if (found.empty()) {
        ++passed;
        if (listed) stale.push_back(name);
      } else {
        ++failed;
        if (!listed) unexpected.push_back(name + ": " + found);
      }
    }
  }
  std::cout << label << ": " << passed << " passed, " << failed << " failed\n";
  for (const auto& line : unexpected) ADD_FAILURE() << "not in conformance/" << list << ": " << line;
  for (const auto& line : stale) ADD_FAILURE() << "passes but is listed in conformance/" << list << ": " << line;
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
