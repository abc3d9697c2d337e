// A file or stdout that sinks write to; every failure is an Io error naming the file.
#pragma once

#include <cstdio>
#include <filesystem>
#include <span>
#include <string>

#include "systems/core/result.hpp"

namespace m4f::compositor::detail {

class FileOutput {
 public:
  static systems::Result<FileOutput> create(const std::filesystem::path& path);
  static FileOutput standard_output();

  FileOutput(FileOutput&& other) noexcept;
  FileOutput& operator=(FileOutput&& other) noexcept;
  FileOutput(const FileOutput&) = delete;
  FileOutput& operator=(const FileOutput&) = delete;
  ~FileOutput();

  systems::Result<void> write(std::span<const std::uint8_t> bytes);
  // Flushes, and closes a file (stdout stays open for the rest of the program).
  systems::Result<void> close();

 private:
  FileOutput(std::FILE* file, std::string name, bool owned) : file_(file), name_(std::move(name)), owned_(owned) {}
  systems::Error io_error(const char* what) const;

  std::FILE* file_;
  std::string name_;
  bool owned_;
};

}  // namespace m4f::compositor::detail
