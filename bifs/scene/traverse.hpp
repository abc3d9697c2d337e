// Scene traversal through the node tables (ISO/IEC 14496-1 §9 scene graph; VRML97 §4.4 scene
// graph structure): a visitor handles the node types it cares about, and every other node is
// descended through its SFNode/MFNode children, as ARCHITECTURE.md asks (no method per node type).
#pragma once

#include <cstdint>
#include <type_traits>

#include "bifs/scene/node.hpp"
#include "systems/core/limits.hpp"
#include "systems/core/result.hpp"

namespace m4f::bifs {

class Visitor {
 public:
  virtual ~Visitor() = default;
  // Called before a node's children; returning false skips them (and leave()).
  virtual bool enter(Node& node) = 0;
  virtual void leave(Node& node) { (void)node; }
};

// Depth-first, pre-order, children in field order (for_each_child: ALL ids, MF order; a PROTO
// instance's expanded body). A node reachable along several paths (DEF/USE) is visited once per
// path, as VRML rendering requires. Deeper than `max_depth` nodes is LimitExceeded, reported
// after the visits made so far. A NULL root visits nothing.
systems::Result<void> traverse(const NodePtr& root, Visitor& visitor,
                               std::uint32_t max_depth = systems::Limits{}.max_node_depth);

// The same with a callable `bool(Node&)` as enter().
template <class Enter>
  requires std::is_invocable_r_v<bool, Enter&, Node&>
systems::Result<void> traverse(const NodePtr& root, Enter&& on_enter,
                               std::uint32_t max_depth = systems::Limits{}.max_node_depth) {
  struct Adapter final : Visitor {
    explicit Adapter(Enter& callable) : callable_(callable) {}
    bool enter(Node& node) override { return callable_(node); }
    Enter& callable_;
  } adapter(on_enter);
  return traverse(root, static_cast<Visitor&>(adapter), max_depth);
}

}  // namespace m4f::bifs
