// Runs a command line the way a user's shell would, for the CLI tests: stdout captured, stderr
// through a file, and the exit code.
#pragma once

#include <filesystem>
#include <string>

namespace m4f::test {

struct CommandRun {
  int status = -1;  // the exit code; -1 when the command could not run or was killed
  std::string out, err;
};

// `binary arguments` through /bin/sh; stderr goes to `stderr_file`, read back into err.
CommandRun run_command(const std::string& binary, const std::string& arguments, const std::filesystem::path& stderr_file);

}  // namespace m4f::test
