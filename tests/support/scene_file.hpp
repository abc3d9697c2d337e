// Decoding a whole MP4 scene file as a terminal does, for the corpus tests: the access units of
// every BIFS command stream into one scene graph, in decoding order, optionally only up to a time
// (`m4face scene --at`) and with the OD streams applied to an OD table.
#pragma once

#include <filesystem>
#include <optional>

#include "bifs/decoder/decoder.hpp"
#include "systems/core/result.hpp"
#include "systems/demux/od_table.hpp"

namespace m4f::test {

struct SceneFileOptions {
  std::optional<double> until;              // seconds; AUs with a later composition time are left out
  systems::demux::OdTable* ods = nullptr;   // when set, the OD streams are decoded into it too
  bifs::QuantOptions quant;
};

// The first error, if any; the commands before it stay applied.
std::optional<systems::Error> decode_scene_file(const std::filesystem::path& path, bifs::SceneGraph& graph,
                                                const SceneFileOptions& options = {});

}  // namespace m4f::test
