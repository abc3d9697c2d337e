// Each subcommand registers its options on the parser and returns the code main() exits with.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace m4f::app {

using Runner = std::function<int()>;

Runner add_info_command(CLI::App& app);
Runner add_scene_command(CLI::App& app);
Runner add_fap_command(CLI::App& app);
Runner add_render_command(CLI::App& app);
Runner add_snapshot_command(CLI::App& app);
Runner add_face_command(CLI::App& app);

// `--link FACE=ES_ID`, repeatable: which Face an FBA stream animates (compositor/player/face_links.hpp).
inline void add_link_option(CLI::App& app, std::vector<std::string>& links) {
  app.add_option("--link", links,
                 "FACE=ES_ID: the FBA stream ES_ID animates the Face whose DEF name or node ID is FACE (repeatable; "
                 "overrides the automatic binding)")
      ->take_all()
      ->allow_extra_args(false);
}

}  // namespace m4f::app
