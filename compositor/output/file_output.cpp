#include "compositor/output/file_output.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "systems/core/precondition.hpp"

namespace m4f::compositor::detail {

using systems::Errc;
using systems::Result;

Result<FileOutput> FileOutput::create(const std::filesystem::path& path) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) {
    systems::Error error = systems::make_error(Errc::Io, fmt::format("cannot create: {}", std::strerror(errno)));
    error.file = path.string();
    return error;
  }
  return FileOutput(file, path.string(), true);
}

FileOutput FileOutput::standard_output() { return FileOutput(stdout, "<stdout>", false); }

FileOutput::FileOutput(FileOutput&& other) noexcept
    : file_(std::exchange(other.file_, nullptr)), name_(std::move(other.name_)), owned_(other.owned_) {}

FileOutput& FileOutput::operator=(FileOutput&& other) noexcept {
  if (this != &other) {
    if (owned_ && file_ != nullptr) std::fclose(file_);
    file_ = std::exchange(other.file_, nullptr);
    name_ = std::move(other.name_);
    owned_ = other.owned_;
  }
  return *this;
}

FileOutput::~FileOutput() {
  if (owned_ && file_ != nullptr) std::fclose(file_);
}

systems::Error FileOutput::io_error(const char* what) const {
  systems::Error error = systems::make_error(Errc::Io, fmt::format("{}: {}", what, std::strerror(errno)));
  error.file = name_;
  return error;
}

Result<void> FileOutput::write(std::span<const std::uint8_t> bytes) {
  if (file_ == nullptr) systems::detail::precondition_failed("write after close");
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) return io_error("cannot write");
  return {};
}

Result<void> FileOutput::close() {
  if (file_ == nullptr) return {};
  std::FILE* file = std::exchange(file_, nullptr);
  const bool flushed = std::fflush(file) == 0;
  if (!flushed) {
    const int saved = errno;
    if (owned_) std::fclose(file);
    errno = saved;
    return io_error("cannot write");
  }
  if (owned_ && std::fclose(file) != 0) return io_error("cannot close");
  return {};
}

}  // namespace m4f::compositor::detail
