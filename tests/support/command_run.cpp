#include "tests/support/command_run.hpp"

#include <sys/wait.h>

#include <cstdio>

namespace m4f::test {

CommandRun run_command(const std::string& binary, const std::string& arguments, const std::filesystem::path& stderr_file) {
  CommandRun result;
  const std::string line = binary + " " + arguments + " 2>" + stderr_file.string();
  FILE* pipe = ::popen(line.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  std::size_t got = 0;
  while ((got = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) result.out.append(buffer, got);
  const int status = ::pclose(pipe);
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (FILE* file = std::fopen(stderr_file.c_str(), "rb")) {
    while ((got = std::fread(buffer, 1, sizeof buffer, file)) > 0) result.err.append(buffer, got);
    std::fclose(file);
  }
  return result;
}

}  // namespace m4f::test
