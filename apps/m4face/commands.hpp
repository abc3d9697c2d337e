// Each subcommand registers its options on the parser and returns the code main() exits with.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace m4f::app {

using Runner = std::function<int()>;

Runner add_info_command(CLI::App& app);
Runner add_scene_command(CLI::App& app);
Runner add_fap_command(CLI::App& app);
Runner add_render_command(CLI::App& app);
Runner add_snapshot_command(CLI::App& app);
Runner add_face_command(CLI::App& app);

}  // namespace m4f::app
