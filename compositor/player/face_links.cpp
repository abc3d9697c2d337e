#include "compositor/player/face_links.hpp"

#include <algorithm>
#include <charconv>
#include <optional>
#include <set>
#include <system_error>
#include <unordered_set>

#include <fmt/format.h>

#include "compositor/player/scene_streams.hpp"

namespace m4f::compositor {

namespace {

namespace sys = systems;
using bifs::Node;
using bifs::NodePtr;

bool is_table_node(const Node& node, std::string_view type) { return !node.is_proto_instance() && node.type_name() == type; }

std::optional<std::uint32_t> decimal(std::string_view text) {
  std::uint32_t value = 0;
  if (text.empty()) return std::nullopt;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::string list_faces(const std::vector<NodePtr>& faces) {
  if (faces.empty()) return "the scene has no Face";
  std::string out = faces.size() == 1 ? "the scene's Face is " : fmt::format("the scene's {} Faces are ", faces.size());
  for (std::size_t i = 0; i < faces.size(); ++i) out += (i == 0 ? "" : ", ") + describe_face(*faces[i]);
  return out;
}

std::string list_streams(std::span<const std::uint32_t> streams) {
  if (streams.empty()) return "none";
  std::string out;
  for (const std::uint32_t es_id : streams) out += (out.empty() ? "" : ", ") + std::to_string(es_id);
  return out;
}

// Every AnimationStream of the scene with the path from the root to it (the first path found,
// depth first in field order), each node once.
struct AnimationStreamPath {
  NodePtr node;
  std::vector<NodePtr> ancestors;  // root first, its parent last
};

std::vector<AnimationStreamPath> animation_streams(const NodePtr& root, std::uint32_t max_depth) {
  std::vector<AnimationStreamPath> found;
  if (!root) return found;
  std::unordered_set<const Node*> seen;
  std::vector<NodePtr> path;
  // An explicit stack of (node, depth) so that a deep scene cannot exhaust the call stack.
  std::vector<std::pair<NodePtr, std::size_t>> pending{{root, 0}};
  while (!pending.empty()) {
    auto [node, depth] = std::move(pending.back());
    pending.pop_back();
    if (!seen.insert(node.get()).second || depth > max_depth) continue;
    path.resize(depth);
    if (is_table_node(*node, "AnimationStream")) found.push_back({node, path});
    path.push_back(node);
    std::vector<NodePtr> children;
    bifs::for_each_child(*node, [&](const NodePtr& child) { children.push_back(child); });
    for (auto child = children.rbegin(); child != children.rend(); ++child) pending.emplace_back(*child, depth + 1);
  }
  return found;
}

// The first Face below `top` (itself included), depth first in field order.
NodePtr first_face_below(const NodePtr& top, std::uint32_t max_depth) {
  std::unordered_set<const Node*> seen;
  std::vector<std::pair<NodePtr, std::size_t>> pending{{top, 0}};
  while (!pending.empty()) {
    auto [node, depth] = std::move(pending.back());
    pending.pop_back();
    if (!seen.insert(node.get()).second || depth > max_depth) continue;
    if (is_table_node(*node, "Face")) return node;
    std::vector<NodePtr> children;
    bifs::for_each_child(*node, [&](const NodePtr& child) { children.push_back(child); });
    for (auto child = children.rbegin(); child != children.rend(); ++child) pending.emplace_back(*child, depth + 1);
  }
  return nullptr;
}

}  // namespace

sys::Result<FaceLinkOverride> parse_face_link(std::string_view text) {
  const auto equals = text.rfind('=');
  const auto expected = [&] {
    return sys::make_error(sys::Errc::Invalid,
                           fmt::format("--link '{}': expected FACE=ES_ID (FACE a DEF name or node ID, ES_ID a number)", text));
  };
  if (equals == std::string_view::npos || equals == 0) return expected();
  const auto es_id = decimal(text.substr(equals + 1));
  if (!es_id) return expected();
  return FaceLinkOverride{std::string(text.substr(0, equals)), *es_id};
}

std::string_view face_link_reason_name(FaceLinkReason reason) {
  switch (reason) {
    case FaceLinkReason::Override: return "override";
    case FaceLinkReason::AnimationStream: return "animation_stream";
    case FaceLinkReason::OnlyFaceAndStream: return "only_face_and_stream";
  }
  return "unknown";
}

std::string describe_face(const Node& face) {
  if (!face.name().empty()) return fmt::format("'{}'", face.name());
  if (face.id() != 0) return fmt::format("ID {}", face.id());
  return "an unnamed Face";
}

sys::Result<FaceLinks> resolve_face_links(const bifs::SceneGraph& graph, const sys::demux::OdTable& objects,
                                          std::span<const std::uint32_t> fba_streams,
                                          std::span<const FaceLinkOverride> overrides) {
  const bifs::NodeSpec* face_spec = bifs::node_by_name("Face");
  const std::vector<NodePtr> faces = face_spec != nullptr ? graph.find_all(face_spec->tag) : std::vector<NodePtr>{};
  const std::uint32_t max_depth = graph.limits().max_node_depth;
  FaceLinks out;
  std::set<std::uint32_t> overridden;  // streams an override binds: no other rule binds them
  std::set<const Node*> taken;         // Faces already animated

  const auto is_fba = [&](std::uint32_t es_id) {
    return std::find(fba_streams.begin(), fba_streams.end(), es_id) != fba_streams.end();
  };
  const auto link = [&](std::uint32_t es_id, const NodePtr& face, FaceLinkReason reason, std::string why) {
    taken.insert(face.get());
    out.links.push_back({es_id, face, reason, std::move(why)});
  };

  for (const FaceLinkOverride& o : overrides) {
    const std::string option = fmt::format("--link {}={}", o.face, o.es_id);
    const auto id = decimal(o.face);
    const NodePtr named = id ? graph.find_by_id(*id) : graph.find_by_name(o.face);
    const bool in_scene = named && std::find(faces.begin(), faces.end(), named) != faces.end();
    if (!in_scene) {
      const std::string what = !named ? fmt::format("no node has the {} {}", id ? "ID" : "DEF name", id ? o.face : "'" + o.face + "'")
                               : !is_table_node(*named, "Face") ? fmt::format("{} is a {} node, not a Face", o.face, named->type_name())
                                                                : fmt::format("Face {} is not in the scene", o.face);
      return sys::make_error(sys::Errc::Invalid, fmt::format("{}: {} ({})", option, what, list_faces(faces)));
    }
    if (!is_fba(o.es_id))
      return sys::make_error(sys::Errc::Invalid, fmt::format("{}: ES {} is not an FBA stream of the file (FBA streams: {})",
                                                             option, o.es_id, list_streams(fba_streams)));
    const auto earlier = std::find_if(out.links.begin(), out.links.end(), [&](const FaceLink& l) { return l.face == named; });
    if (earlier != out.links.end()) {
      if (earlier->es_id == o.es_id) continue;
      return sys::make_error(sys::Errc::Invalid, fmt::format("{}: Face {} is already animated by ES {} ({})", option,
                                                             describe_face(*named), earlier->es_id, earlier->why));
    }
    overridden.insert(o.es_id);
    link(o.es_id, named, FaceLinkReason::Override, option);
  }

  const std::vector<AnimationStreamPath> anims = animation_streams(graph.root(), max_depth);
  for (const std::uint32_t es_id : fba_streams) {
    if (overridden.count(es_id) != 0) continue;
    for (const AnimationStreamPath& anim : anims) {
      const auto* url = anim.node->get_if<std::vector<bifs::Url>>("url");
      if (url == nullptr) continue;
      for (const bifs::Url& item : *url) {
        const auto od_id = object_descriptor_id(item);
        if (!od_id) continue;
        const std::vector<std::uint16_t> streams = objects.stream_ids(*od_id);
        if (std::find(streams.begin(), streams.end(), es_id) == streams.end()) continue;
        const std::string named_anim = anim.node->name().empty() ? "an AnimationStream" : fmt::format("AnimationStream '{}'", anim.node->name());
        NodePtr face;
        for (auto ancestor = anim.ancestors.rbegin(); ancestor != anim.ancestors.rend() && !face; ++ancestor)
          face = first_face_below(*ancestor, max_depth);
        if (!face) {
          out.warnings.push_back(fmt::format("ES {}: {} names it (OD {}) but has no Face near it", es_id, named_anim, *od_id));
        } else if (taken.count(face.get()) != 0) {
          out.warnings.push_back(fmt::format("ES {}: {} names it (OD {}), but its Face {} is already animated", es_id,
                                             named_anim, *od_id, describe_face(*face)));
        } else {
          link(es_id, face, FaceLinkReason::AnimationStream,
               fmt::format("{} has url od:{}, whose OD lists ES {}; the nearest Face is {}", named_anim, *od_id, es_id,
                           describe_face(*face)));
        }
        break;  // one url item per AnimationStream is enough
      }
    }
  }

  const auto bound = [&](std::uint32_t es_id) {
    return std::any_of(out.links.begin(), out.links.end(), [&](const FaceLink& l) { return l.es_id == es_id; });
  };
  if (faces.size() == 1 && fba_streams.size() == 1 && !bound(fba_streams[0]) && taken.count(faces[0].get()) == 0) {
    link(fba_streams[0], faces[0], FaceLinkReason::OnlyFaceAndStream,
         fmt::format("the scene's only Face {} and the file's only FBA stream", describe_face(*faces[0])));
  }
  for (const std::uint32_t es_id : fba_streams) {
    if (bound(es_id)) continue;
    out.warnings.push_back(fmt::format("FBA stream ES {} animates no Face: {}; the FBA streams are {}; choose with --link FACE={}",
                                       es_id, list_faces(faces), list_streams(fba_streams), es_id));
  }
  return out;
}

}  // namespace m4f::compositor
