// The IOD and OD commands as BT text in GPAC's dump layout (gf_odf_dump_*: zero and false fields
// omitted), for `m4face scene --commands`.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "systems/od/commands.hpp"

namespace m4f::app {

// The muxInfo GPAC's MP4 loader adds to the ESDs of OD commands (loader_isom.c): media streams
// get `muxInfo MuxInfo { fileName "<file>#<ES_ID>" streamFormat "MP4" }`, clock-reference streams
// `muxInfo MuxInfo { duration <ms> }`, their track's duration. An empty `file`: no muxInfo (the
// IOD has none).
struct MuxSource {
  std::string file;
  std::map<std::uint32_t, std::uint32_t> track_duration_ms;  // by track ID
};

std::string bt_object_descriptor(const systems::od::ObjectDescriptor& descriptor, int indent,
                                 const MuxSource& mux = {});
// One OD command: `UPDATE OD [ … ]`, `REMOVE OD [ids]`, `UPDATE ESD in N esDescr [ … ]`,
// `REMOVE ESD FROM N [ids]`, each line starting at `indent`.
std::string bt_od_command(const systems::od::Command& command, int indent, const MuxSource& mux = {});

}  // namespace m4f::app
