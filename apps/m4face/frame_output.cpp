#include "apps/m4face/frame_output.hpp"

#include <cmath>
#include <filesystem>
#include <regex>

#include "compositor/output/png_sink.hpp"
#include "compositor/output/raw_sink.hpp"
#include "compositor/output/y4m_sink.hpp"

namespace m4f::app {

namespace fs = std::filesystem;

bool parse_size(const std::string& text, std::uint32_t& width, std::uint32_t& height) {
  static const std::regex pattern(R"((\d{1,5})[xX](\d{1,5}))");
  std::smatch match;
  if (!std::regex_match(text, match, pattern)) return false;
  width = std::uint32_t(std::stoul(match[1]));
  height = std::uint32_t(std::stoul(match[2]));
  return width > 0 && height > 0;
}

std::string implied_format(const std::string& output) {
  if (output == "-") return "y4m";
  const std::string extension = fs::path(output).extension().string();
  if (extension == ".y4m") return "y4m";
  if (extension == ".rgba" || extension == ".raw") return "rgba";
  return "png";
}

systems::Result<std::unique_ptr<compositor::FrameSink>> open_sink(const std::string& format, const std::string& output,
                                                                 double fps) {
  if (format == "png") {
    if (output == "-") return systems::make_error(systems::Errc::Invalid, "PNG frames go to a folder, not to stdout");
    return compositor::open_png_sequence(output);
  }
  if (format == "rgba") {
    if (output == "-") return compositor::open_raw_rgba_stdout();
    return compositor::open_raw_rgba_file(output);
  }
  compositor::Y4mOptions y4m;
  // A rate as a fraction: whole rates exactly, others to 1/1000 (29.97 -> 29970:1000).
  if (std::abs(fps - std::round(fps)) < 1e-9) {
    y4m.rate_numerator = std::uint32_t(std::round(fps));
  } else {
    y4m.rate_numerator = std::uint32_t(std::round(fps * 1000));
    y4m.rate_denominator = 1000;
  }
  if (output == "-") return compositor::open_y4m_stdout(y4m);
  return compositor::open_y4m_file(output, y4m);
}

}  // namespace m4f::app
