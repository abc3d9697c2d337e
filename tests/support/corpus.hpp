// Locating the external corpus: M4FACE_CORPUS unset means skip (with a visible line); set but
// missing means fail.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>

namespace m4f::test {

// The corpus root, or nullopt when M4FACE_CORPUS is unset. Fails the calling test (through
// ADD_FAILURE) when it is set and the folder does not exist.
std::optional<std::filesystem::path> corpus_root();

// What a shell command prints on stdout (stderr is left alone).
std::string command_output(const std::string& command);

// A list of corpus scenes with reasons, one "<group>/<scene> <reason>" per line, '#' comments.
std::map<std::string, std::string> read_scene_list(const std::filesystem::path& file);

// Runs `difference(scene_folder)` (empty when ours agrees with GPAC's) on every corpus scene
// (`bifs/face/*`, `bifs/testsuite/*`) that has `gpac_file`, prints "<label>: N passed, M
// failed", and fails the test for a differing scene that `known_failures` (a read_scene_list
// file) does not list, and for a listed scene that agrees.
void check_corpus_scenes(const std::filesystem::path& root, const std::string& gpac_file,
                         const std::filesystem::path& known_failures, const std::string& label,
                         const std::function<std::string(const std::filesystem::path&)>& difference);

// The contents of a text file ("" when it cannot be read).
std::string file_text(const std::filesystem::path& path);

// For use at the top of a test: skips with a message when the corpus is not configured.
#define M4F_REQUIRE_CORPUS(var)                                                          \
  const auto var##_opt = ::m4f::test::corpus_root();                                     \
  if (!var##_opt) GTEST_SKIP() << "M4FACE_CORPUS is not set: corpus test skipped";       \
  const std::filesystem::path& var = *var##_opt;                                         \
  ASSERT_TRUE(std::filesystem::is_directory(var)) << "M4FACE_CORPUS=" << var << " is missing"

}  // namespace m4f::test
