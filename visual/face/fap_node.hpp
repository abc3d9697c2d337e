// FapFrame ⇄ the BIFS FAP node and its Viseme and Expression children (ISO/IEC 14496-1 §9
// FAP/Viseme/Expression nodes; ../shared/spec/face-nodes.md §3–§4, fap-semantics.md §7): the
// one place where decoded FAP streams, BIFS commands and ROUTEs meet. Field ALL id k of the FAP
// node holds FAP k + 1; an integer field of +I (bifs::kUnsetInt32, 0x80000000) is "not set".
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "bifs/scene/scene_graph.hpp"
#include "systems/core/result.hpp"
#include "visual/fap/fap_frame.hpp"

namespace m4f::visual::face {

// The frame a FAP node holds: +I fields are Unset, other values Set; FAP 1 (2) is Set when the
// viseme (expression) field holds a Viseme (Expression) node, else Unset. A select outside 0..14
// (visemes) or 0..6 (expressions) is reserved: read as 0 (the neutral entry, so it adds nothing)
// with a warning; a blend or intensity outside 0..63 is clamped with a warning. A node that is
// not a FAP node reads as all Unset, with a warning. `number` is 0. Warnings, when asked for,
// are appended to `warnings` (the caller decides how often to show them).
FapFrame read_fap_node(const bifs::Node& fap, std::vector<std::string>* warnings = nullptr);

// Makes the FAP node hold `frame`: Unset FAPs become +I, Set, Retained and Interpolated ones
// their value; FAP 1 and 2 update the Viseme/Expression child (created when there is none, the
// field set to NULL when the FAP is Unset). Only fields whose value differs are written, through
// `graph` so that its observers see each change; an equal frame writes nothing. Returns how many
// fields changed (children's fields included). Invalid when `fap` is not a FAP node.
systems::Result<std::size_t> write_fap_node(bifs::SceneGraph& graph, bifs::Node& fap, const FapFrame& frame);

}  // namespace m4f::visual::face
