// m4face render FILE -o DIR|FILE|-: the scene played from --from to --to and drawn offscreen at
// --fps, as numbered PNG files, a Y4M stream or raw RGBA; m4face snapshot FILE --at T -o IMAGE.png:
// one frame.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/m4face/commands.hpp"
#include "apps/m4face/frame_output.hpp"
#include "apps/m4face/progress.hpp"
#include "compositor/output/png_sink.hpp"
#include "compositor/player/frame_renderer.hpp"

namespace m4f::app {
namespace {

namespace fs = std::filesystem;
using compositor::FrameRenderer;

struct RenderOptions {
  std::string path;
  std::string output;
  std::string size;
  double fps = 25;
  double from = 0;
  std::optional<double> to;
  std::string format;
  bool json = false;
  std::vector<std::string> links;
};

struct SnapshotOptions {
  std::string path;
  std::string output;
  std::string size;
  double at = 0;
  std::vector<std::string> links;
};

int fail(const char* command, const std::string& message) {
  std::fprintf(stderr, "m4face %s: %s\n", command, message.c_str());
  return 1;
}

void print_warnings(const char* command, FrameRenderer& session) {
  for (const auto& warning : session.take_warnings()) std::fprintf(stderr, "m4face %s: warning: %s\n", command, warning.c_str());
}

systems::Result<std::unique_ptr<FrameRenderer>> open_session(const std::string& path, const std::string& size,
                                                             const std::vector<std::string>& links) {
  compositor::FrameRendererOptions options;
  if (!size.empty() && !parse_size(size, options.width, options.height))
    return systems::make_error(systems::Errc::Invalid, fmt::format("--size {}: expected WIDTHxHEIGHT, e.g. 640x480", size));
  for (const std::string& link : links) {
    M4F_TRY_ASSIGN(auto parsed, compositor::parse_face_link(link));
    options.player.face_links.push_back(std::move(parsed));
  }
  return FrameRenderer::open(path, options);
}

int run_render(const RenderOptions& o) {
  if (!(o.fps > 0 && o.fps <= 1000)) return fail("render", fmt::format("--fps {}: expected a rate in (0, 1000]", o.fps));
  if (!(o.from >= 0)) return fail("render", "--from must be 0 or later");
  auto session = open_session(o.path, o.size, o.links);
  if (!session) return fail("render", session.error().describe());
  const double end = o.to.value_or(std::max((*session)->player().end_time(), o.from));
  if (end < o.from) return fail("render", fmt::format("--to {} is before --from {}", end, o.from));
  // Frames at from + k/fps while before `end`; a still scene (end == from) gives one frame.
  const auto frames = std::max<std::uint64_t>(1, std::uint64_t(std::ceil((end - o.from) * o.fps - 1e-9)));
  const std::string format = o.format.empty() ? implied_format(o.output) : o.format;
  auto sink = open_sink(format, o.output, o.fps);
  if (!sink) return fail("render", sink.error().describe());

  const auto started = std::chrono::steady_clock::now();
  Progress progress("rendering", frames);
  std::uint64_t written = 0;
  for (std::uint64_t k = 0; k < frames; ++k) {
    auto frame = (*session)->render_at(o.from + double(k) / o.fps);
    if (!frame) {
      progress.done();
      print_warnings("render", **session);
      static_cast<void>((*sink)->finish());
      return fail("render", fmt::format("frame {}: {}", k, frame.error().describe()));
    }
    if (auto wrote = (*sink)->write(*frame); !wrote) {
      progress.done();
      return fail("render", wrote.error().describe());
    }
    ++written;
    progress.advance();
  }
  progress.done();
  if (auto finished = (*sink)->finish(); !finished) return fail("render", finished.error().describe());
  print_warnings("render", **session);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const auto& stats = (*session)->renderer().stats();
  if (o.json && o.output != "-") {
    const nlohmann::ordered_json summary{{"schema", "m4face-render/1"},
                                         {"file", o.path},
                                         {"output", o.output},
                                         {"format", format},
                                         {"width", (*session)->width()},
                                         {"height", (*session)->height()},
                                         {"fps", o.fps},
                                         {"from", o.from},
                                         {"to", end},
                                         {"frames", written},
                                         {"seconds", seconds},
                                         {"frames_per_second", seconds > 0 ? double(written) / seconds : 0.0},
                                         {"shapes_last_frame", stats.shapes},
                                         {"triangles_last_frame", stats.triangles}};
    std::cout << summary.dump(2) << "\n";
  }
  std::fprintf(stderr, "m4face render: %llu frames of %ux%u at %g fps (%g s to %g s) to %s, in %.2f s (%.1f frames/s)\n",
               static_cast<unsigned long long>(written), (*session)->width(), (*session)->height(), o.fps, o.from, end,
               o.output == "-" ? "stdout" : o.output.c_str(), seconds, seconds > 0 ? double(written) / seconds : 0.0);
  return 0;
}

int run_snapshot(const SnapshotOptions& o) {
  if (!(o.at >= 0)) return fail("snapshot", "--at must be 0 or later");
  auto session = open_session(o.path, o.size, o.links);
  if (!session) return fail("snapshot", session.error().describe());
  auto frame = (*session)->render_at(o.at);
  print_warnings("snapshot", **session);
  if (!frame) return fail("snapshot", frame.error().describe());
  if (auto wrote = compositor::write_png_file(o.output, *frame); !wrote) return fail("snapshot", wrote.error().describe());
  std::fprintf(stderr, "m4face snapshot: %ux%u at %g s to %s\n", frame->width, frame->height, o.at, o.output.c_str());
  return 0;
}

}  // namespace

Runner add_render_command(CLI::App& app) {
  auto options = std::make_shared<RenderOptions>();
  app.add_option("file", options->path, "MP4 file with a BIFS scene")->required();
  app.add_option("-o,--output", options->output, "a folder for PNG frames, a .y4m or .rgba file, or - for a Y4M stream on stdout")
      ->required();
  app.add_option("--size", options->size, "frame size WIDTHxHEIGHT (default: the scene's size, else 640x480)");
  app.add_option("--fps", options->fps, "frames per second (default 25)");
  app.add_option("--from", options->from, "first frame's scene time in seconds (default 0)");
  app.add_option("--to", options->to, "end time in seconds, not included (default: the scene's end)");
  app.add_option("--format", options->format, "png, y4m or rgba (default: from the output)")
      ->check(CLI::IsMember({"png", "y4m", "rgba"}));
  app.add_flag("--json", options->json, "print a JSON summary on stdout (not with -o -)");
  add_link_option(app, options->links);
  return [options] { return run_render(*options); };
}

Runner add_snapshot_command(CLI::App& app) {
  auto options = std::make_shared<SnapshotOptions>();
  app.add_option("file", options->path, "MP4 file with a BIFS scene")->required();
  app.add_option("--at", options->at, "scene time in seconds (default 0)");
  app.add_option("-o,--output", options->output, "PNG file to write")->required();
  app.add_option("--size", options->size, "frame size WIDTHxHEIGHT (default: the scene's size, else 640x480)");
  add_link_option(app, options->links);
  return [options] { return run_snapshot(*options); };
}

}  // namespace m4f::app
