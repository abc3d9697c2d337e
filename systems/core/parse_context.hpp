// The state every parser carries: limits, strictness, the context path for errors and warnings.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "systems/core/limits.hpp"
#include "systems/core/result.hpp"

namespace m4f::systems {

struct Warning {
  std::string context;
  std::uint64_t bit_offset = Error::kNoOffset;
  std::string message;
  std::uint32_t line = 0;  // text inputs: 1-based line and column, as in Error
  std::uint32_t column = 0;
  std::string describe() const;
};

// Where a token of a text input starts.
struct TextPosition {
  std::uint64_t byte = 0;  // from the start of the input
  std::uint32_t line = 0;  // 1-based
  std::uint32_t column = 0;  // 1-based, in bytes
};

class ParseContext {
 public:
  explicit ParseContext(Limits limits = {}, Strictness strictness = Strictness::Normal,
                        std::string file = {})
      : limits_(limits), strictness_(strictness), file_(std::move(file)) {}

  const Limits& limits() const { return limits_; }
  Strictness strictness() const { return strictness_; }
  bool strict() const { return strictness_ == Strictness::Strict; }
  bool permissive() const { return strictness_ == Strictness::Permissive; }
  const std::string& file() const { return file_; }

  void push(std::string segment) { path_.push_back(std::move(segment)); }
  void pop() { path_.pop_back(); }
  std::size_t depth() const { return path_.size(); }
  std::string path() const;

  Error error(Errc code, std::uint64_t bit_offset, std::string message) const;
  Error error(Errc code, TextPosition at, std::string message) const;
  void warn(std::uint64_t bit_offset, std::string message);
  void warn(TextPosition at, std::string message);
  const std::vector<Warning>& warnings() const { return warnings_; }
  std::vector<Warning> take_warnings() { return std::exchange(warnings_, {}); }

 private:
  void record(Warning warning);

  static constexpr std::size_t kMaxWarnings = 1000;
  Limits limits_;
  Strictness strictness_;
  std::string file_;
  std::vector<std::string> path_;
  std::vector<Warning> warnings_;
  std::uint64_t dropped_warnings_ = 0;
};

// Pushes one path segment for the lifetime of the scope.
class ScopedPath {
 public:
  ScopedPath(ParseContext& context, std::string segment) : context_(context) {
    context_.push(std::move(segment));
  }
  ~ScopedPath() { context_.pop(); }
  ScopedPath(const ScopedPath&) = delete;
  ScopedPath& operator=(const ScopedPath&) = delete;

 private:
  ParseContext& context_;
};

}  // namespace m4f::systems
