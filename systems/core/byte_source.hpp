// Random-access byte input: a file read on demand or a buffer in memory.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "systems/core/result.hpp"

namespace m4f::systems {

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual std::uint64_t size() const = 0;
  // Fills `out` from `offset`; Truncated if the source ends first.
  virtual Result<void> read_at(std::uint64_t offset, std::span<std::uint8_t> out) const = 0;
  virtual const std::string& name() const = 0;
};

Result<std::shared_ptr<ByteSource>> open_file_source(const std::string& path);
std::shared_ptr<ByteSource> memory_source(std::vector<std::uint8_t> bytes, std::string name = "<memory>");

// Reads a whole (small) file; used for AUs, fixtures and text inputs.
Result<std::vector<std::uint8_t>> read_file(const std::string& path, std::uint64_t max_bytes);

}  // namespace m4f::systems
