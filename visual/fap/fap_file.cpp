#include "visual/fap/fap_file.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <span>
#include <string_view>
#include <utility>

#include <fmt/format.h>

namespace m4f::visual {

using systems::Errc;
using systems::Error;
using systems::ParseContext;
using systems::Result;
using systems::ScopedPath;
using systems::TextPosition;

namespace {

constexpr std::size_t kChunkBytes = 64 * 1024;
// A real line is at most a few hundred bytes; the bound keeps a hostile file's memory small.
constexpr std::size_t kMaxLineBytes = 1 << 20;
constexpr std::size_t kMaskEntries = kFapCount;
// Greta writes FAP 1..69 (fap-semantics.md §11); the 69th entry is ignored.
constexpr std::size_t kGretaMaskEntries = kFapCount + 1;
// The BIFS "unset" marker INT32_MIN is no FAP value (decision G1), so the range is symmetric.
constexpr double kMaxValue = std::numeric_limits<std::int32_t>::max();

struct Line {
  std::string_view text;  // without the line feed; valid until the next LineReader::next
  std::uint64_t byte = 0;
  std::uint32_t number = 0;
};

// Lines of a ByteSource, read in chunks so that memory holds one line and one chunk.
class LineReader {
 public:
  explicit LineReader(std::shared_ptr<systems::ByteSource> source) : source_(std::move(source)) {}

  Result<bool> next(Line& line, const ParseContext& context) {
    std::size_t scan = start_;
    for (;;) {
      const std::size_t newline = buffer_.find('\n', scan);
      if (newline != std::string::npos) {
        emit(line, newline);
        start_ = newline + 1;
        return true;
      }
      if (buffer_.size() - start_ > kMaxLineBytes) {
        return context.error(Errc::LimitExceeded, TextPosition{buffer_offset_ + start_, line_number_ + 1, 1},
                             fmt::format("a line longer than {} bytes", kMaxLineBytes));
      }
      if (read_ == source_->size()) {
        if (start_ == buffer_.size()) return false;
        emit(line, buffer_.size());
        start_ = buffer_.size();
        return true;
      }
      buffer_.erase(0, start_);
      buffer_offset_ += start_;
      start_ = 0;
      scan = buffer_.size();
      const std::size_t count = std::size_t(std::min<std::uint64_t>(kChunkBytes, source_->size() - read_));
      buffer_.resize(scan + count);
      M4F_TRY(source_->read_at(read_, std::span(reinterpret_cast<std::uint8_t*>(buffer_.data() + scan), count)));
      read_ += count;
    }
  }

  // Just past the last byte, as an editor shows it.
  TextPosition end() const {
    if (last_line_ended_) return {source_->size(), line_number_ + 1, 1};
    return {source_->size(), std::max<std::uint32_t>(line_number_, 1), std::uint32_t(last_length_ + 1)};
  }

  const std::string& name() const { return source_->name(); }

 private:
  void emit(Line& line, std::size_t stop) {
    line.text = std::string_view(buffer_).substr(start_, stop - start_);
    line.byte = buffer_offset_ + start_;
    line.number = ++line_number_;
    last_line_ended_ = stop < buffer_.size();
    last_length_ = line.text.size();
  }

  std::shared_ptr<systems::ByteSource> source_;
  std::string buffer_;
  std::size_t start_ = 0;             // where the next line starts in buffer_
  std::uint64_t buffer_offset_ = 0;   // file offset of buffer_[0]
  std::uint64_t read_ = 0;            // bytes taken from the source
  std::uint32_t line_number_ = 0;
  bool last_line_ended_ = true;       // the last line read had its line feed (true for "no line")
  std::size_t last_length_ = 0;
};

struct Token {
  std::string_view text;
  std::uint32_t column = 0;  // 1-based
};

// CR counts as a blank, so CRLF files and trailing blanks need nothing else.
constexpr bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

void split(std::string_view text, std::vector<Token>& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && is_blank(text[i])) ++i;
    const std::size_t start = i;
    while (i < text.size() && !is_blank(text[i])) ++i;
    if (i > start) tokens.push_back({text.substr(start, i - start), std::uint32_t(start + 1)});
  }
}

// Comment lines start with '#' after any blanks; blank lines carry nothing either.
bool significant(const std::vector<Token>& tokens) { return !tokens.empty() && tokens.front().text.front() != '#'; }

std::optional<std::uint64_t> parse_unsigned(std::string_view text) {
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::optional<std::int64_t> parse_integer(std::string_view text) {
  if (text.size() > 1 && text.front() == '+' && text[1] != '-') text.remove_prefix(1);
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return value;
}

enum class NumberError { None, NotANumber, Infinite, NaN, OutOfRange };

struct Number {
  double value = 0;
  NumberError error = NumberError::None;
};

// A decimal number as strtod writes it (no hexadecimal), with an optional leading '+'.
Number parse_number(std::string_view text) {
  if (text.size() > 1 && text.front() == '+' && text[1] != '-') text.remove_prefix(1);
  Number number;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), number.value);
  if (ec == std::errc::result_out_of_range) {
    number.error = NumberError::OutOfRange;
  } else if (ec != std::errc{} || end != text.data() + text.size()) {
    number.error = NumberError::NotANumber;
  } else if (std::isinf(number.value)) {
    number.error = NumberError::Infinite;
  } else if (std::isnan(number.value)) {
    number.error = NumberError::NaN;
  }
  return number;
}

bool is_integer_syntax(std::string_view text) { return text.find_first_of(".eE") == std::string_view::npos; }

// A token as error messages show it: quoted, control and non-ASCII bytes escaped, long ones cut.
std::string quoted(std::string_view token) {
  constexpr std::size_t kShown = 40;
  std::string out = "'";
  for (const char c : token.substr(0, kShown)) {
    const auto byte = static_cast<unsigned char>(c);
    out += byte < 0x20 || byte >= 0x7F ? fmt::format("\\x{:02X}", byte) : std::string(1, c);
  }
  return out + (token.size() > kShown ? "...'" : "'");
}

std::string fap_label(int fap) {
  const FapInfo& info = *fap_info(fap);
  return fmt::format("FAP {} {}", fap, info.name);
}

constexpr std::array<const char*, 4> kVisemeFields{"viseme_select1", "viseme_select2", "viseme_blend", "viseme_def"};
constexpr std::array<int, 4> kVisemeMax{kVisemeSelectMax, kVisemeSelectMax, kBlendMax, 1};
constexpr std::array<const char*, 6> kExpressionFields{"expression_select1", "expression_intensity1", "expression_select2",
                                                       "expression_intensity2", "init_face", "expression_def"};
constexpr std::array<int, 6> kExpressionMax{kExpressionSelectMax, kBlendMax, kExpressionSelectMax, kBlendMax, 1, 1};

// Tokens a masked FAP takes on a values line.
constexpr std::size_t tokens_of(int fap) {
  return fap == kVisemeFap ? kVisemeFields.size() : fap == kExpressionFap ? kExpressionFields.size() : 1;
}

std::string_view version_text(FapFileVersion version) { return version == FapFileVersion::V2_0 ? "2.0" : "2.1"; }

}  // namespace

struct FapFileReader::State {
  State(std::shared_ptr<systems::ByteSource> source, FapReadOptions read_options)
      : options(read_options), context(options.limits, options.strictness, source->name()), lines(std::move(source)) {}

  FapReadOptions options;
  ParseContext context;
  LineReader lines;
  FapFileHeader header;
  Line line;
  std::vector<Token> tokens;
  bool holding_line = false;  // open() read the first mask line already
  bool finished = false;
  std::uint64_t frames = 0;
  std::array<bool, kFapCount> mask{};
  bool extra_entry = false;  // the 69th mask entry is set: one more value to skip
  bool warned_extra = false;
  bool warned_float = false;
  std::optional<Error> failed;

  TextPosition at(const Token& token) const { return {line.byte + token.column - 1, line.number, token.column}; }
  TextPosition line_end() const {
    const std::uint32_t column = tokens.empty() ? 1 : tokens.back().column + std::uint32_t(tokens.back().text.size());
    return {line.byte + column - 1, line.number, column};
  }

  // The next line that is neither blank nor a comment, split into tokens.
  Result<bool> significant_line() {
    if (holding_line) {
      holding_line = false;
      return true;
    }
    for (;;) {
      M4F_TRY_ASSIGN(const bool more, lines.next(line, context));
      if (!more) return false;
      split(line.text, tokens);
      if (significant(tokens)) return true;
    }
  }

  Result<void> open() {
    M4F_TRY_ASSIGN(bool more, significant_line());
    // SEMAINE example3.fap starts with a lone "960" of unknown meaning.
    if (more && tokens.size() == 1 && parse_unsigned(tokens[0].text)) {
      context.warn(at(tokens[0]), fmt::format("a lone number {} before the first mask is skipped", quoted(tokens[0].text)));
      M4F_TRY_ASSIGN(more, significant_line());
    }
    if (!more) return context.error(Errc::Invalid, lines.end(), "no header line and no frame");
    if (tokens[0].text == "0" || tokens[0].text == "1") {
      // SEMAINE example2.fap has no header: its first line is a mask.
      header.present = false;
      header.frame_rate = options.default_frame_rate;
      holding_line = true;
      context.warn(at(tokens[0]), fmt::format("no header line; the frame rate is taken as {}", header.frame_rate));
      return {};
    }
    return parse_header();
  }

  Result<void> parse_header() {
    ScopedPath path(context, "header");
    if (tokens.size() < 3) {
      return context.error(Errc::Invalid, line_end(), "a header line is '<version> <name> <frame rate> <frame count>'");
    }
    const std::string_view version = tokens[0].text;
    if (version == "2.1") {
      header.version = FapFileVersion::V2_1;
    } else if (version == "2.0") {
      header.version = FapFileVersion::V2_0;
      context.warn(at(tokens[0]), "version 2.0 is read as 2.1");
    } else if (version == "0.0") {
      return context.error(Errc::Unsupported, at(tokens[0]), "version 0.0 is a BAP (body animation) file, not a FAP file");
    } else {
      return context.error(Errc::Unsupported, at(tokens[0]),
                           fmt::format("unknown .fap version {} (2.0 and 2.1 are known)", quoted(version)));
    }
    const Token& rate = tokens[tokens.size() - 2];
    const Number frame_rate = parse_number(rate.text);
    if (frame_rate.error != NumberError::None || !(frame_rate.value > 0)) {
      return context.error(Errc::Invalid, at(rate), fmt::format("frame rate {} is not a positive number", quoted(rate.text)));
    }
    header.frame_rate = frame_rate.value;
    const Token& count = tokens.back();
    const auto frame_count = parse_unsigned(count.text);
    if (!frame_count) {
      return context.error(Errc::Invalid, at(count), fmt::format("frame count {} is not a whole number", quoted(count.text)));
    }
    header.frame_count = *frame_count;
    // The name may hold blanks ("AU Interpolation_1131.fap"): everything between the version
    // and the frame rate.
    if (tokens.size() > 3) {
      const Token& first = tokens[1];
      const Token& last = tokens[tokens.size() - 3];
      header.name = std::string(line.text.substr(first.column - 1, last.column - first.column + last.text.size()));
    }
    return {};
  }

  Result<void> parse_mask() {
    ScopedPath path(context, "mask");
    if (tokens.size() != kMaskEntries && tokens.size() != kGretaMaskEntries) {
      const TextPosition where = tokens.size() > kGretaMaskEntries ? at(tokens[kGretaMaskEntries]) : line_end();
      return context.error(Errc::Invalid, where,
                           fmt::format("a mask line has 68 entries (or 69); this one has {}", tokens.size()));
    }
    for (std::size_t i = 0; i < tokens.size(); ++i) {
      const std::string_view entry = tokens[i].text;
      if (entry != "0" && entry != "1") {
        const std::string what = i < kMaskEntries ? "the mask entry of " + fap_label(int(i) + 1) : "the 69th mask entry";
        return context.error(Errc::Invalid, at(tokens[i]), fmt::format("{} is {}, not 0 or 1", what, quoted(entry)));
      }
      if (i < kMaskEntries) mask[i] = entry == "1";
    }
    extra_entry = tokens.size() == kGretaMaskEntries && tokens.back().text == "1";
    if (extra_entry && !warned_extra) {
      warned_extra = true;
      context.warn(at(tokens.back()), "the 69th mask entry is set: its value is skipped (here and later)");
    }
    return {};
  }

  Result<std::uint8_t> parse_subfield(const Token& token, int fap, const char* field, int max) {
    const auto value = parse_integer(token.text);
    if (!value) {
      return context.error(Errc::Invalid, at(token),
                           fmt::format("FAP {} {}: {} is not an integer", fap, field, quoted(token.text)));
    }
    if (*value < 0 || *value > max) {
      return context.error(Errc::Invalid, at(token), fmt::format("FAP {} {}: {} is outside 0..{}", fap, field, *value, max));
    }
    return std::uint8_t(*value);
  }

  Result<std::int32_t> parse_low_level(const Token& token, int fap) {
    const Number number = parse_number(token.text);
    const auto fail = [&](std::string_view problem) {
      return context.error(Errc::Invalid, at(token), fmt::format("{}: {} {}", fap_label(fap), quoted(token.text), problem));
    };
    switch (number.error) {
      case NumberError::None: break;
      case NumberError::NotANumber: return fail("is not a number");
      case NumberError::Infinite: return fail("is infinite");
      case NumberError::NaN: return fail("is NaN, not a number");
      case NumberError::OutOfRange: return fail("is out of range");
    }
    // Xface reads values as floats (fap-semantics.md §11): round half away from zero.
    const double rounded = std::round(number.value);
    if (std::fabs(rounded) > kMaxValue) {
      return fail(fmt::format("is out of range: FAP values are integers from -{0} to {0}", std::int64_t(kMaxValue)));
    }
    if (!is_integer_syntax(token.text) && context.strict() && !warned_float) {
      warned_float = true;
      context.warn(at(token), fmt::format("{}: {} is not an integer; it and later ones are rounded", fap_label(fap), quoted(token.text)));
    }
    return std::int32_t(rounded);
  }

  Result<void> parse_values(FapFrame& frame) {
    std::size_t wanted = 1 + (extra_entry ? 1 : 0);
    for (int fap = 1; fap <= kFapCount; ++fap) {
      if (mask[std::size_t(fap - 1)]) wanted += tokens_of(fap);
    }
    if (tokens.size() != wanted) {
      const TextPosition where = tokens.size() > wanted ? at(tokens[wanted]) : line_end();
      return context.error(Errc::Invalid, where,
                           fmt::format("the mask calls for {} values after the frame number; the line has {}", wanted - 1,
                                       tokens.size() - 1));
    }
    const auto number = parse_unsigned(tokens[0].text);
    if (!number) {
      return context.error(Errc::Invalid, at(tokens[0]),
                           fmt::format("frame number {} is not a whole number", quoted(tokens[0].text)));
    }
    frame = FapFrame{};
    frame.number = *number;
    std::size_t t = 1;
    for (int fap = 1; fap <= kFapCount; ++fap) {
      if (!mask[std::size_t(fap - 1)]) continue;
      if (fap == kVisemeFap) {
        std::array<std::uint8_t, 4> v{};
        for (std::size_t i = 0; i < v.size(); ++i) {
          M4F_TRY_ASSIGN(v[i], parse_subfield(tokens[t++], fap, kVisemeFields[i], kVisemeMax[i]));
        }
        frame.set_viseme({v[0], v[1], v[2], v[3] == 1});
      } else if (fap == kExpressionFap) {
        std::array<std::uint8_t, 6> e{};
        for (std::size_t i = 0; i < e.size(); ++i) {
          M4F_TRY_ASSIGN(e[i], parse_subfield(tokens[t++], fap, kExpressionFields[i], kExpressionMax[i]));
        }
        frame.set_expression({e[0], e[1], e[2], e[3], e[4] == 1, e[5] == 1});
      } else {
        M4F_TRY_ASSIGN(const std::int32_t value, parse_low_level(tokens[t++], fap));
        frame.set_value(fap, value);
      }
    }
    return {};
  }

  Result<bool> next(FapFrame& frame) {
    if (finished) return false;
    M4F_TRY_ASSIGN(bool more, significant_line());
    if (!more) {
      finished = true;
      if (header.present && header.frame_count != frames) {
        context.warn(lines.end(), fmt::format("the header declares {} frames; the file has {}", header.frame_count, frames));
      }
      return false;
    }
    ScopedPath path(context, fmt::format("frame[{}]", frames));
    if (frames >= options.limits.max_frames) {
      return context.error(Errc::LimitExceeded, at(tokens[0]), fmt::format("more than {} frames", options.limits.max_frames));
    }
    M4F_TRY(parse_mask());
    const std::uint32_t mask_line = line.number;
    M4F_TRY_ASSIGN(more, significant_line());
    if (!more) {
      return context.error(Errc::Truncated, lines.end(),
                           fmt::format("the file ends after the mask on line {}; its values line is missing", mask_line));
    }
    M4F_TRY(parse_values(frame));
    ++frames;
    return true;
  }
};

FapFileReader::FapFileReader(std::unique_ptr<State> state) : state_(std::move(state)) {}
FapFileReader::FapFileReader(FapFileReader&&) noexcept = default;
FapFileReader& FapFileReader::operator=(FapFileReader&&) noexcept = default;
FapFileReader::~FapFileReader() = default;

Result<FapFileReader> FapFileReader::open(std::shared_ptr<systems::ByteSource> source, FapReadOptions options) {
  auto state = std::make_unique<State>(std::move(source), options);
  M4F_TRY(state->open());
  return FapFileReader(std::move(state));
}

Result<FapFileReader> FapFileReader::open_file(const std::string& path, FapReadOptions options) {
  M4F_TRY_ASSIGN(auto source, systems::open_file_source(path));
  return open(std::move(source), options);
}

const FapFileHeader& FapFileReader::header() const { return state_->header; }
Result<bool> FapFileReader::next(FapFrame& frame) {
  // After an error the position inside the file is unknown: every later call repeats it.
  if (state_->failed) return *state_->failed;
  auto more = state_->next(frame);
  if (!more) state_->failed = more.error();
  return more;
}
std::uint64_t FapFileReader::frames_read() const { return state_->frames; }
const std::vector<systems::Warning>& FapFileReader::warnings() const { return state_->context.warnings(); }

Result<FapSequence> read_fap(std::shared_ptr<systems::ByteSource> source, FapReadOptions options,
                             std::vector<systems::Warning>* warnings) {
  M4F_TRY_ASSIGN(FapFileReader reader, FapFileReader::open(std::move(source), options));
  FapSequence sequence;
  sequence.header = reader.header();
  FapFrame frame;
  for (;;) {
    M4F_TRY_ASSIGN(const bool more, reader.next(frame));
    if (!more) break;
    sequence.frames.push_back(frame);
  }
  if (warnings != nullptr) *warnings = reader.warnings();
  return sequence;
}

Result<FapSequence> read_fap_file(const std::string& path, FapReadOptions options, std::vector<systems::Warning>* warnings) {
  M4F_TRY_ASSIGN(auto source, systems::open_file_source(path));
  return read_fap(std::move(source), options, warnings);
}

// ---------------------------------------------------------------------------------------------
// Writing.

namespace {

Error write_error(const std::string& path, std::string context, std::string message) {
  Error error = systems::make_error(Errc::Invalid, std::move(message), Error::kNoOffset, std::move(context));
  error.file = path;
  return error;
}

Result<void> append_header(std::string& out, const FapFileHeader& header, std::uint64_t frame_count, const std::string& path) {
  // The reader takes the name as everything between version and rate, trimmed, on one line.
  const std::string& name = header.name;
  if (name.find('\n') != std::string::npos) return write_error(path, "header", "the name holds a line break");
  if (!name.empty() && (is_blank(name.front()) || is_blank(name.back()))) {
    return write_error(path, "header", "the name starts or ends with a blank, which a reader drops");
  }
  if (!std::isfinite(header.frame_rate) || !(header.frame_rate > 0)) {
    return write_error(path, "header", fmt::format("frame rate {} is not a positive number", header.frame_rate));
  }
  // fmt's shortest form reads back to the same double.
  out += fmt::format("{} {}{}{} {}\n", version_text(header.version), name, name.empty() ? "" : " ", header.frame_rate,
                     frame_count);
  return {};
}

Result<void> append_frame(std::string& out, const FapFrame& frame, std::uint64_t index, const std::string& path) {
  const auto fail = [&](std::string message) { return write_error(path, fmt::format("frame[{}]", index), std::move(message)); };
  for (int fap = 1; fap <= kFapCount; ++fap) {
    out += frame.state(fap) == FapState::Unset ? '0' : '1';
    out += fap == kFapCount ? '\n' : ' ';
  }
  out += fmt::format("{}", frame.number);
  for (int fap = 1; fap <= kFapCount; ++fap) {
    if (frame.state(fap) == FapState::Unset) continue;
    if (fap == kVisemeFap) {
      const VisemeParams& v = frame.viseme();
      const std::array<int, 4> fields{v.select1, v.select2, v.blend, v.define ? 1 : 0};
      for (std::size_t i = 0; i < fields.size(); ++i) {
        if (fields[i] > kVisemeMax[i]) return fail(fmt::format("FAP 1 {} is {}, above {}", kVisemeFields[i], fields[i], kVisemeMax[i]));
        out += fmt::format(" {}", fields[i]);
      }
    } else if (fap == kExpressionFap) {
      const ExpressionParams& e = frame.expression();
      const std::array<int, 6> fields{e.select1, e.intensity1, e.select2, e.intensity2, e.init_face ? 1 : 0, e.define ? 1 : 0};
      for (std::size_t i = 0; i < fields.size(); ++i) {
        if (fields[i] > kExpressionMax[i]) {
          return fail(fmt::format("FAP 2 {} is {}, above {}", kExpressionFields[i], fields[i], kExpressionMax[i]));
        }
        out += fmt::format(" {}", fields[i]);
      }
    } else {
      const std::int32_t value = frame.value(fap);
      if (value == std::numeric_limits<std::int32_t>::min()) {
        return fail(fmt::format("{} is {}, the BIFS 'unset' marker, which no reader takes", fap_label(fap), value));
      }
      out += fmt::format(" {}", value);
    }
  }
  out += '\n';
  return {};
}

}  // namespace

Result<FapFileWriter> FapFileWriter::create(const std::string& path, const FapFileHeader& header) {
  std::string text;
  M4F_TRY(append_header(text, header, header.frame_count, path));
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) {
    Error error = systems::make_error(Errc::Io, fmt::format("cannot create: {}", std::strerror(errno)));
    error.file = path;
    return error;
  }
  FapFileWriter writer(file, path, header.frame_count);
  M4F_TRY(writer.put(text));
  return writer;
}

FapFileWriter::FapFileWriter(FapFileWriter&& other) noexcept
    : file_(std::exchange(other.file_, nullptr)),
      path_(std::move(other.path_)),
      expected_(other.expected_),
      written_(other.written_) {}

FapFileWriter::~FapFileWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

Result<void> FapFileWriter::put(const std::string& text) {
  if (file_ == nullptr) detail::precondition_failed("FapFileWriter used after finish()");
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) {
    Error error = systems::make_error(Errc::Io, fmt::format("write failed: {}", std::strerror(errno)));
    error.file = path_;
    return error;
  }
  return {};
}

Result<void> FapFileWriter::write(const FapFrame& frame) {
  std::string text;
  M4F_TRY(append_frame(text, frame, written_, path_));
  M4F_TRY(put(text));
  ++written_;
  return {};
}

Result<void> FapFileWriter::finish() {
  if (file_ == nullptr) detail::precondition_failed("FapFileWriter::finish() called twice");
  const bool closed = std::fclose(std::exchange(file_, nullptr)) == 0;
  if (!closed) {
    Error error = systems::make_error(Errc::Io, fmt::format("close failed: {}", std::strerror(errno)));
    error.file = path_;
    return error;
  }
  if (written_ != expected_) {
    return write_error(path_, "header", fmt::format("the header declares {} frames; {} were written", expected_, written_));
  }
  return {};
}

Result<std::string> format_fap(const FapSequence& sequence) {
  std::string text;
  M4F_TRY(append_header(text, sequence.header, sequence.frames.size(), {}));
  for (std::size_t i = 0; i < sequence.frames.size(); ++i) M4F_TRY(append_frame(text, sequence.frames[i], i, {}));
  return text;
}

Result<void> write_fap_file(const std::string& path, const FapSequence& sequence) {
  FapFileHeader header = sequence.header;
  header.frame_count = sequence.frames.size();
  M4F_TRY_ASSIGN(FapFileWriter writer, FapFileWriter::create(path, header));
  for (const FapFrame& frame : sequence.frames) M4F_TRY(writer.write(frame));
  return writer.finish();
}

}  // namespace m4f::visual
