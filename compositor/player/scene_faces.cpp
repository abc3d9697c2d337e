#include "compositor/player/scene_faces.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "visual/face/fap_node.hpp"

namespace m4f::compositor {

namespace {

std::string face_name(const bifs::Node& face) {
  return face.name().empty() ? (face.id() != 0 ? fmt::format("Face {}", face.id()) : std::string("a Face"))
                             : fmt::format("Face {}", face.name());
}

}  // namespace

systems::Result<void> SceneFaces::update(bifs::SceneGraph& graph) {
  // Another scene (or graph) holds other nodes: start over.
  if (&graph != graph_ || graph.generation() != generation_) {
    faces_.clear();
    graph_ = &graph;
    generation_ = graph.generation();
  }
  const bifs::NodeSpec* face_spec = bifs::node_by_name("Face");
  if (face_spec == nullptr) return {};
  const std::vector<bifs::NodePtr> faces = graph.find_all(face_spec->tag);
  std::erase_if(faces_, [](const auto& entry) { return entry.second.face.expired(); });
  for (const bifs::NodePtr& face : faces) {
    Animated& animated = faces_[face.get()];
    if (!animated.animator) {
      auto animator = visual::face::FaceAnimator::create(*model_);
      if (!animator) return std::move(animator).error();
      auto rendered = visual::face::RenderedFace::create(graph, *model_);
      if (!rendered) return std::move(rendered).error();
      animated.face = face;
      animated.animator = std::make_unique<visual::face::FaceAnimator>(std::move(*animator));
      animated.rendered = std::make_unique<visual::face::RenderedFace>(std::move(*rendered));
    }
    const auto* fdp = face->get_if<bifs::NodePtr>("fdp");
    if (fdp != nullptr && *fdp && !animated.warned_fdp) {
      animated.warned_fdp = true;
      warnings_.push_back(fmt::format("{}: its FDP (model adaptation, FaceDefTables) is not applied yet; the default face is drawn",
                                      face_name(*face)));
    }
    visual::FapFrame frame;
    if (const auto* fap = face->get_if<bifs::NodePtr>("fap"); fap != nullptr && *fap) {
      std::vector<std::string> read_warnings;
      frame = visual::face::read_fap_node(**fap, &read_warnings);
      for (auto& warning : read_warnings) {
        std::string placed = fmt::format("{}: {}", face_name(*face), warning);
        if (std::find(seen_warnings_.begin(), seen_warnings_.end(), placed) == seen_warnings_.end()) {
          seen_warnings_.push_back(placed);
          warnings_.push_back(std::move(placed));
        }
      }
    }
    // renderedFace is the animator's (face-nodes.md §2): what a scene puts there is replaced.
    const auto* shown = face->get_if<std::vector<bifs::NodePtr>>("renderedFace");
    const bool ours = shown != nullptr && shown->size() == 1 && shown->front() == animated.rendered->root();
    if (!ours && shown != nullptr && !shown->empty() && !animated.warned_rendered) {
      animated.warned_rendered = true;
      warnings_.push_back(fmt::format("{}: renderedFace is the face animator's output; the scene's nodes there are replaced",
                                      face_name(*face)));
    }
    if (animated.drawn && ours && frame == animated.frame) continue;
    M4F_TRY(animated.rendered->write(graph, *face, animated.animator->animate(frame)));
    animated.frame = frame;
    animated.drawn = true;
  }
  return {};
}

std::vector<std::string> SceneFaces::take_warnings() { return std::exchange(warnings_, {}); }

}  // namespace m4f::compositor
