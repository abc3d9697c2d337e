// m4face face play|sheet|export: the default face model on its own, animated by a FAP sequence
// (.fap, .fba or the FBA track of an MP4 file) and drawn as frames, laid out as a contact sheet of
// its expressions and visemes, or written as an animated glTF binary.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/m4face/commands.hpp"
#include "apps/m4face/frame_output.hpp"
#include "apps/m4face/progress.hpp"
#include "compositor/output/contact_sheet.hpp"
#include "compositor/output/png_sink.hpp"
#include "compositor/player/face_stage.hpp"
#include "visual/face/default_model.hpp"
#include "visual/face/face_export.hpp"
#include "visual/face/fap_source.hpp"
#include "visual/fap/visemes.hpp"

namespace m4f::app {
namespace {

struct PlayOptions {
  std::string input;
  std::string output;
  std::string size = "640x480";
  std::string format;
  std::optional<std::uint32_t> es_id;
  float yaw = 0;
  bool json = false;
};

struct SheetOptions {
  std::string output;
  std::string cell = "300x340";
  float yaw = 0;
};

struct ExportOptions {
  std::string input;
  std::string output;
  std::optional<std::uint32_t> es_id;
};

int fail(const char* command, const std::string& message) {
  std::fprintf(stderr, "m4face face %s: %s\n", command, message.c_str());
  return 1;
}

void print_warnings(const char* command, const visual::face::FapSource& source) {
  for (const auto& warning : source.warnings()) {
    std::fprintf(stderr, "m4face face %s: warning: %s\n", command, warning.describe().c_str());
  }
}

systems::Result<std::unique_ptr<compositor::FaceStage>> open_stage(const std::string& size, float yaw) {
  compositor::FaceStageOptions options;
  if (!parse_size(size, options.width, options.height)) {
    return systems::make_error(systems::Errc::Invalid, fmt::format("size {}: expected WIDTHxHEIGHT, e.g. 640x480", size));
  }
  options.yaw_degrees = yaw;
  return compositor::FaceStage::create(visual::face::default_face_model(), options);
}

int run_play(const PlayOptions& o) {
  auto source = visual::face::FapSource::open_file(o.input, o.es_id);
  if (!source) return fail("play", source.error().describe());
  auto stage = open_stage(o.size, o.yaw);
  if (!stage) return fail("play", stage.error().describe());
  const std::string format = o.format.empty() ? implied_format(o.output) : o.format;
  auto sink = open_sink(format, o.output, source->frame_rate());
  if (!sink) return fail("play", sink.error().describe());

  const auto started = std::chrono::steady_clock::now();
  Progress progress("animating", source->declared_frames().value_or(0));
  std::uint64_t written = 0;
  visual::face::TimedFapFrame frame;
  for (;;) {
    auto more = source->next(frame);
    if (!more) {
      progress.done();
      static_cast<void>((*sink)->finish());
      return fail("play", more.error().describe());
    }
    if (!*more) break;
    auto image = (*stage)->render(frame.faps, frame.time);
    if (!image) {
      progress.done();
      static_cast<void>((*sink)->finish());
      return fail("play", fmt::format("frame {}: {}", written, image.error().describe()));
    }
    if (auto wrote = (*sink)->write(*image); !wrote) {
      progress.done();
      return fail("play", wrote.error().describe());
    }
    ++written;
    progress.advance();
  }
  progress.done();
  if (auto finished = (*sink)->finish(); !finished) return fail("play", finished.error().describe());
  print_warnings("play", *source);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const double fps = seconds > 0 ? double(written) / seconds : 0.0;
  if (o.json && o.output != "-") {
    const nlohmann::ordered_json summary{{"schema", "m4face-face-play/1"},
                                         {"file", o.input},
                                         {"output", o.output},
                                         {"format", format},
                                         {"width", (*stage)->width()},
                                         {"height", (*stage)->height()},
                                         {"frame_rate", source->frame_rate()},
                                         {"frames", written},
                                         {"seconds", seconds},
                                         {"frames_per_second", fps}};
    std::cout << summary.dump(2) << "\n";
  }
  std::fprintf(stderr, "m4face face play: %llu frames of %ux%u at %g fps to %s, in %.2f s (%.1f frames/s)\n",
               static_cast<unsigned long long>(written), (*stage)->width(), (*stage)->height(), source->frame_rate(),
               o.output == "-" ? "stdout" : o.output.c_str(), seconds, fps);
  return 0;
}

int run_sheet(const SheetOptions& o) {
  auto stage = open_stage(o.cell, o.yaw);
  if (!stage) return fail("sheet", stage.error().describe());
  auto side = open_stage(o.cell, o.yaw + 35);
  if (!side) return fail("sheet", side.error().describe());
  compositor::ContactSheet sheet((*stage)->width(), (*stage)->height(), 7,
                                 "m4face default face: the six expressions (FAP 2, intensity 63) and the 14 visemes (FAP 1, blend 63)");
  auto add = [&](compositor::FaceStage& on, const visual::FapFrame& frame, const std::string& caption) -> systems::Result<void> {
    M4F_TRY_ASSIGN(const auto image, on.render(frame));
    sheet.add(image, caption);
    return {};
  };
  auto expression = [](int code) {
    visual::FapFrame frame;
    frame.set_expression({std::uint8_t(code), visual::kBlendMax, 0, 0, false, false});
    return frame;
  };
  // Row 1: neutral and the expressions; rows 2-3: the visemes; row 4: the expressions turned.
  for (int code = 0; code <= visual::kExpressionSelectMax; ++code) {
    const std::string caption = code == 0 ? "neutral" : std::string(visual::kExpressions[std::size_t(code)].name);
    if (auto added = add(**stage, expression(code), caption); !added) return fail("sheet", added.error().describe());
  }
  for (int code = 1; code <= visual::kVisemeSelectMax; ++code) {
    visual::FapFrame frame;
    frame.set_viseme({std::uint8_t(code), 0, visual::kBlendMax, false});
    const auto& info = visual::kVisemes[std::size_t(code)];
    if (auto added = add(**stage, frame, fmt::format("{} {} /{}/", code, info.label, info.phonemes)); !added) {
      return fail("sheet", added.error().describe());
    }
  }
  for (int code = 0; code <= visual::kExpressionSelectMax; ++code) {
    const std::string caption = code == 0 ? "neutral, turned" : std::string(visual::kExpressions[std::size_t(code)].name);
    if (auto added = add(**side, expression(code), caption); !added) return fail("sheet", added.error().describe());
  }
  if (auto wrote = compositor::write_png_file(o.output, sheet.frame()); !wrote) return fail("sheet", wrote.error().describe());
  const auto image = sheet.frame();
  std::fprintf(stderr, "m4face face sheet: 28 cells of %ux%u in a %ux%u sheet to %s\n", (*stage)->width(),
               (*stage)->height(), image.width, image.height, o.output.c_str());
  return 0;
}

int run_export(const ExportOptions& o) {
  auto source = visual::face::FapSource::open_file(o.input, o.es_id);
  if (!source) return fail("export", source.error().describe());
  const auto started = std::chrono::steady_clock::now();
  auto written = visual::face::export_face_animation(visual::face::default_face_model(), *source, o.output);
  if (!written) return fail("export", written.error().describe());
  print_warnings("export", *source);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  std::fprintf(stderr, "m4face face export: %llu frames at %g fps, %.1f MiB, to %s in %.2f s\n",
               static_cast<unsigned long long>(written->frames), source->frame_rate(), double(written->bytes) / (1 << 20),
               o.output.c_str(), seconds);
  return 0;
}

}  // namespace

Runner add_face_command(CLI::App& app) {
  app.require_subcommand(1);
  auto play = std::make_shared<PlayOptions>();
  CLI::App* play_app = app.add_subcommand("play", "Animate the default face model with a FAP sequence and draw it offscreen");
  play_app->add_option("input", play->input, ".fap, .fba or .mp4 file")->required();
  play_app->add_option("-o,--output", play->output, "a folder for PNG frames, a .y4m or .rgba file, or - for a Y4M stream on stdout")
      ->required();
  play_app->add_option("--size", play->size, "frame size WIDTHxHEIGHT")->capture_default_str();
  play_app->add_option("--format", play->format, "png, y4m or rgba (default: from the output)")
      ->check(CLI::IsMember({"png", "y4m", "rgba"}));
  play_app->add_option("--es-id", play->es_id, "the FBA stream of an MP4 file (default: the first)");
  play_app->add_option("--yaw", play->yaw, "turn the camera about the head by this many degrees, toward the face's left");
  play_app->add_flag("--json", play->json, "print a JSON summary on stdout (not with -o -)");

  auto sheet = std::make_shared<SheetOptions>();
  CLI::App* sheet_app = app.add_subcommand("sheet", "Draw the default face's expressions and visemes as one labelled PNG");
  sheet_app->add_option("-o,--output", sheet->output, "PNG file to write")->required();
  sheet_app->add_option("--cell", sheet->cell, "size of one cell WIDTHxHEIGHT")->capture_default_str();
  sheet_app->add_option("--yaw", sheet->yaw, "turn the camera about the head by this many degrees");

  auto exported = std::make_shared<ExportOptions>();
  CLI::App* export_app = app.add_subcommand(
      "export", "Write the default face animated by a FAP sequence as glTF (.glb): a head rotation channel and one morph target per frame");
  export_app->add_option("input", exported->input, ".fap, .fba or .mp4 file")->required();
  export_app->add_option("-o,--output", exported->output, ".glb file to write")->required();
  export_app->add_option("--es-id", exported->es_id, "the FBA stream of an MP4 file (default: the first)");

  return [=] {
    if (play_app->parsed()) return run_play(*play);
    if (sheet_app->parsed()) return run_sheet(*sheet);
    return run_export(*exported);
  };
}

}  // namespace m4f::app
