#include "systems/core/log.hpp"

#include <cstdio>
#include <mutex>
#include <set>

namespace m4f::systems::log {
namespace {

struct State {
  std::mutex mutex;
  Sink sink;
  Level min_level = Level::Warning;
  std::set<std::string, std::less<>> seen;
};

State& state() {
  static State instance;
  return instance;
}

const char* level_name(Level level) {
  switch (level) {
    case Level::Debug: return "debug";
    case Level::Info: return "info";
    case Level::Warning: return "warning";
    case Level::Error: return "error";
  }
  return "";
}

}  // namespace

void set_sink(Sink sink) {
  std::lock_guard lock(state().mutex);
  state().sink = std::move(sink);
}

void set_min_level(Level level) {
  std::lock_guard lock(state().mutex);
  state().min_level = level;
}

void write(Level level, std::string_view message) {
  std::lock_guard lock(state().mutex);
  if (level < state().min_level) return;
  if (state().sink) {
    state().sink(level, message);
    return;
  }
  std::fprintf(stderr, "m4face: %s: %.*s\n", level_name(level), int(message.size()), message.data());
}

void warn_once(std::string_view key, std::string_view message) {
  {
    std::lock_guard lock(state().mutex);
    if (!state().seen.emplace(key).second) return;
  }
  write(Level::Warning, message);
}

}  // namespace m4f::systems::log
