// Scene traversal (ISO/IEC 14496-1 §9; VRML97 §4.4).
#include "bifs/scene/traverse.hpp"

#include <fmt/format.h>

namespace m4f::bifs {
namespace {

// Returns false once the depth limit is hit, which stops the whole traversal.
bool visit(const NodePtr& node, Visitor& visitor, std::uint32_t depth, std::uint32_t max_depth) {
  if (depth >= max_depth) return false;
  if (!visitor.enter(*node)) return true;
  bool ok = true;
  for_each_child(*node, [&](const NodePtr& child) { ok = ok && visit(child, visitor, depth + 1, max_depth); });
  visitor.leave(*node);
  return ok;
}

}  // namespace

systems::Result<void> traverse(const NodePtr& root, Visitor& visitor, std::uint32_t max_depth) {
  if (root && !visit(root, visitor, 0, max_depth))
    return systems::make_error(systems::Errc::LimitExceeded, fmt::format("scene deeper than {} nodes", max_depth));
  return {};
}

}  // namespace m4f::bifs
