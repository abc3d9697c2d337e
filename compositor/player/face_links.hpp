// Which Face node each FBA stream animates (../shared/spec/face-nodes.md §10, candidate B: a
// visual FBA elementary stream declared in an object descriptor; ISO/IEC 14496-1 §7.2 object
// descriptors, §9 AnimationStream and Face nodes). The standard's binding is unknown; the rule is
// docs/DECISIONS.md P8, in this order:
//   1. an override `--link FACE=ES_ID` (FACE: a DEF name or a numeric node ID);
//   2. an AnimationStream node whose url names an OD that lists the FBA stream: the Face nearest
//      to it (the first Face, in traversal order, below its parent, else below its grandparent,
//      and so on up to the root);
//   3. a scene with exactly one Face and a file with exactly one FBA stream: that pair;
//   4. otherwise the stream is not bound, with a warning that lists the candidates.
// A stream may animate several Faces; a Face is animated by one stream (the first bound).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "bifs/scene/scene_graph.hpp"
#include "systems/core/result.hpp"
#include "systems/demux/od_table.hpp"

namespace m4f::compositor {

// `--link FACE=ES_ID`.
struct FaceLinkOverride {
  std::string face;  // a DEF name, or decimal digits: a node ID
  std::uint32_t es_id = 0;
  bool operator==(const FaceLinkOverride&) const = default;
};

// "FACE=ES_ID"; Invalid, saying what is expected, otherwise.
systems::Result<FaceLinkOverride> parse_face_link(std::string_view text);

enum class FaceLinkReason : std::uint8_t { Override, AnimationStream, OnlyFaceAndStream };
std::string_view face_link_reason_name(FaceLinkReason reason);  // "override", "animation_stream", "only_face_and_stream"

struct FaceLink {
  std::uint32_t es_id = 0;
  bifs::NodePtr face;
  FaceLinkReason reason = FaceLinkReason::Override;
  std::string why;  // for people: the override, the AnimationStream and OD, or the counts
};

struct FaceLinks {
  std::vector<FaceLink> links;        // in the order of `fba_streams`, overrides first
  std::vector<std::string> warnings;  // unbound streams with their candidates, conflicts
};

// How a Face is named in messages: its DEF name, else "ID n", else "an unnamed Face".
std::string describe_face(const bifs::Node& face);

// Applies the rule to the scene as it is now. `fba_streams` are the ES_IDs of the file's FBA
// streams. An override naming no Face of the scene, a stream that is not an FBA stream, or a
// Face another override already gives to a different stream is Invalid, naming the override.
systems::Result<FaceLinks> resolve_face_links(const bifs::SceneGraph& graph, const systems::demux::OdTable& objects,
                                              std::span<const std::uint32_t> fba_streams,
                                              std::span<const FaceLinkOverride> overrides);

}  // namespace m4f::compositor
