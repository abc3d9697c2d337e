#include "systems/core/byte_source.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fmt/format.h>

namespace m4f::systems {
namespace {

Error io_error(const std::string& path, const std::string& what) {
  Error error = make_error(Errc::Io, what + ": " + std::strerror(errno));
  error.file = path;
  return error;
}

class FileSource final : public ByteSource {
 public:
  FileSource(int fd, std::uint64_t size, std::string path) : fd_(fd), size_(size), path_(std::move(path)) {}
  ~FileSource() override { ::close(fd_); }
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;

  std::uint64_t size() const override { return size_; }
  const std::string& name() const override { return path_; }

  Result<void> read_at(std::uint64_t offset, std::span<std::uint8_t> out) const override {
    if (offset > size_ || out.size() > size_ - offset) {
      Error error = make_error(Errc::Truncated,
                               fmt::format("{} bytes wanted, the file ends at byte {}", out.size(), size_),
                               offset * 8);
      error.file = path_;
      return error;
    }
    std::size_t done = 0;
    while (done < out.size()) {
      const ssize_t got = ::pread(fd_, out.data() + done, out.size() - done, off_t(offset + done));
      if (got < 0) {
        if (errno == EINTR) continue;
        return io_error(path_, "read failed");
      }
      if (got == 0) {
        Error error = make_error(Errc::Truncated, "the file shrank while being read", (offset + done) * 8);
        error.file = path_;
        return error;
      }
      done += std::size_t(got);
    }
    return {};
  }

 private:
  int fd_;
  std::uint64_t size_;
  std::string path_;
};

class MemorySource final : public ByteSource {
 public:
  MemorySource(std::vector<std::uint8_t> bytes, std::string name) : bytes_(std::move(bytes)), name_(std::move(name)) {}
  std::uint64_t size() const override { return bytes_.size(); }
  const std::string& name() const override { return name_; }
  Result<void> read_at(std::uint64_t offset, std::span<std::uint8_t> out) const override {
    if (offset > bytes_.size() || out.size() > bytes_.size() - offset) {
      return make_error(Errc::Truncated,
                        fmt::format("{} bytes wanted, the buffer ends at byte {}", out.size(), bytes_.size()),
                        offset * 8);
    }
    std::copy_n(bytes_.begin() + std::ptrdiff_t(offset), out.size(), out.begin());
    return {};
  }

 private:
  std::vector<std::uint8_t> bytes_;
  std::string name_;
};

}  // namespace

Result<std::shared_ptr<ByteSource>> open_file_source(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return io_error(path, "cannot open");
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    Error error = io_error(path, "cannot stat");
    ::close(fd);
    return error;
  }
  if (!S_ISREG(info.st_mode)) {
    ::close(fd);
    Error error = make_error(Errc::Io, "not a regular file");
    error.file = path;
    return error;
  }
  return std::shared_ptr<ByteSource>(std::make_shared<FileSource>(fd, std::uint64_t(info.st_size), path));
}

std::shared_ptr<ByteSource> memory_source(std::vector<std::uint8_t> bytes, std::string name) {
  return std::make_shared<MemorySource>(std::move(bytes), std::move(name));
}

Result<std::vector<std::uint8_t>> read_file(const std::string& path, std::uint64_t max_bytes) {
  M4F_TRY_ASSIGN(auto source, open_file_source(path));
  if (source->size() > max_bytes) {
    Error error = make_error(Errc::LimitExceeded,
                             fmt::format("file of {} bytes is larger than the limit of {}", source->size(), max_bytes));
    error.file = path;
    return error;
  }
  std::vector<std::uint8_t> bytes(source->size());
  M4F_TRY(source->read_at(0, bytes));
  return bytes;
}

}  // namespace m4f::systems
