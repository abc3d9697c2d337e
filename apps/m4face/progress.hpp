// A progress bar on stderr, drawn only when stderr is a terminal so that logs and pipes stay clean.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include <unistd.h>

namespace m4f::app {

class Progress {
 public:
  Progress(std::string label, std::uint64_t total) : label_(std::move(label)), total_(total), shown_(isatty(2) != 0) {}
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress() { done(); }

  void advance(std::uint64_t steps = 1) {
    done_ += steps;
    if (!shown_ || total_ == 0) return;
    const auto percent = unsigned(done_ * 100 / total_);
    if (percent == last_percent_) return;
    last_percent_ = percent;
    drawn_ = true;
    constexpr unsigned kWidth = 30;
    const unsigned filled = percent * kWidth / 100;
    std::fprintf(stderr, "\r%s [%s%s] %3u%%", label_.c_str(), std::string(filled, '#').c_str(),
                 std::string(kWidth - filled, ' ').c_str(), percent);
    std::fflush(stderr);
  }

  // Clears the bar so that the messages after it start on a clean line.
  void done() {
    if (!drawn_) return;
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    drawn_ = false;
  }

 private:
  std::string label_;
  std::uint64_t total_ = 0, done_ = 0;
  bool shown_ = false, drawn_ = false;
  unsigned last_percent_ = 101;  // none drawn yet
};

}  // namespace m4f::app
