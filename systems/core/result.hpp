// Result<T> and Error: how every parser of m4face reports failure without throwing.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace m4f::systems {

enum class Errc : std::uint8_t {
  Truncated,      // the input ended before the syntax did
  Invalid,        // a value the syntax forbids
  Unsupported,    // valid, but a part of the standard we do not implement (or is unknown)
  LimitExceeded,  // a Limits bound was reached
  Io,             // the operating system refused a read or a write
};

const char* errc_name(Errc code);

struct Error {
  static constexpr std::uint64_t kNoOffset = ~std::uint64_t{0};

  Errc code = Errc::Invalid;
  std::string message;
  std::string context;                  // e.g. "moov/trak[2]/mdia/minf/stbl/stsz"
  std::string file;                     // empty when the input is not a file
  std::uint64_t bit_offset = kNoOffset; // from the start of the file or buffer
  // Text inputs (.fap files) place errors by 1-based line and column (in bytes); 0 = not text.
  std::uint32_t line = 0;
  std::uint32_t column = 0;

  // One line: "file: byte 1234 (bit 3): context: Invalid: message", or for text inputs
  // "file: line 7, column 12: context: Invalid: message".
  std::string describe() const;
};

Error make_error(Errc code, std::string message, std::uint64_t bit_offset = Error::kNoOffset,
                 std::string context = {});

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : state_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  Result(Error error) : state_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & { return std::get<0>(state_); }
  const T& value() const& { return std::get<0>(state_); }
  T&& value() && { return std::get<0>(std::move(state_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

  const Error& error() const& { return std::get<1>(state_); }
  Error&& error() && { return std::get<1>(std::move(state_)); }

 private:
  std::variant<T, Error> state_;
};

template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return !error_.has_value(); }
  explicit operator bool() const { return ok(); }
  const Error& error() const& { return *error_; }
  Error&& error() && { return std::move(*error_); }

 private:
  std::optional<Error> error_;
};

}  // namespace m4f::systems

#define M4F_CONCAT_INNER(a, b) a##b
#define M4F_CONCAT(a, b) M4F_CONCAT_INNER(a, b)

// Propagates the error of a Result<...> expression.
#define M4F_TRY(expr) M4F_TRY_IMPL(M4F_CONCAT(m4f_try_, __LINE__), expr)
#define M4F_TRY_IMPL(tmp, expr)                                              \
  do {                                                                       \
    auto&& tmp = (expr);                                                     \
    if (!tmp) return std::move(tmp).error();                                 \
  } while (false)

// Declares or assigns `lhs` from the value of a Result<T> expression, or propagates its error.
#define M4F_TRY_ASSIGN(lhs, expr) M4F_TRY_ASSIGN_IMPL(M4F_CONCAT(m4f_result_, __LINE__), lhs, expr)
#define M4F_TRY_ASSIGN_IMPL(tmp, lhs, expr)                                  \
  auto tmp = (expr);                                                         \
  if (!tmp) return std::move(tmp).error();                                   \
  lhs = std::move(*tmp)
