// Library diagnostics go to a replaceable sink; the library itself never writes to stdout.
#pragma once

#include <functional>
#include <string>
#include <string_view>

namespace m4f::systems::log {

enum class Level { Debug, Info, Warning, Error };

using Sink = std::function<void(Level, std::string_view)>;

// Replaces the sink; the default writes warnings and errors to stderr.
void set_sink(Sink sink);
void set_min_level(Level level);
void write(Level level, std::string_view message);

inline void info(std::string_view message) { write(Level::Info, message); }
inline void warn(std::string_view message) { write(Level::Warning, message); }

// Writes `message` the first time `key` is seen in this process.
void warn_once(std::string_view key, std::string_view message);

}  // namespace m4f::systems::log
