// The IOD and OD commands as BT text in GPAC's dump layout (gf_odf_dump_*: zero and false fields
// omitted), for `m4face scene --commands`.
#pragma once

#include <string>

#include "systems/od/commands.hpp"

namespace m4f::app {

// `mux_file`: for ESDs that name tracks of an MP4 file, GPAC adds `muxInfo MuxInfo { fileName
// "<file>#<track>" streamFormat "MP4" }`; empty to leave it out (the IOD has none).
std::string bt_object_descriptor(const systems::od::ObjectDescriptor& descriptor, int indent,
                                 const std::string& mux_file = {});
// One OD command: `UPDATE OD [ … ]`, `REMOVE OD [ids]`, `UPDATE ESD in N esDescr [ … ]`,
// `REMOVE ESD FROM N [ids]`, each line starting at `indent`.
std::string bt_od_command(const systems::od::Command& command, int indent, const std::string& mux_file = {});

}  // namespace m4f::app
