// m4face: the command line of the MPEG-4 face terminal. Argument parsing and printing only.
#include <cstdio>
#include <map>

#include <CLI/CLI.hpp>

#include "apps/m4face/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"m4face: an MPEG-4 terminal for scenes with faces"};
  app.set_version_flag("--version", "m4face 0.1.0");
  app.require_subcommand(1);
  std::map<CLI::App*, m4f::app::Runner> runners;
  const auto add = [&](m4f::app::Runner (*adder)(CLI::App&), const char* name, const char* description) {
    CLI::App* sub = app.add_subcommand(name, description);
    runners[sub] = adder(*sub);
  };
  add(&m4f::app::add_info_command, "info", "Show the systems layer of an MPEG-4 file: IOD, streams, OD commands");
  add(&m4f::app::add_scene_command, "scene", "Decode the BIFS scene of an MPEG-4 file (BT or JSON)");
  add(&m4f::app::add_fap_command, "fap", "Encode, decode and measure facial animation (FBA) streams and .fap files");
  add(&m4f::app::add_render_command, "render", "Play a scene and draw it offscreen: PNG frames, a Y4M stream or raw RGBA");
  add(&m4f::app::add_snapshot_command, "snapshot", "Draw one frame of a scene at a time, as a PNG file");
  add(&m4f::app::add_face_command, "face", "The default face model animated by FAPs: play a .fap/.fba/.mp4, draw the expression and viseme sheet, export glTF");
  CLI11_PARSE(app, argc, argv);
  for (auto& [sub, run] : runners) {
    if (sub->parsed()) return run();
  }
  return 2;
}
