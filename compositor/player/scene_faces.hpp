// The Face nodes of a scene, animated: for each Face, what its FAP node holds now (written there
// by a bound FBA stream, by BIFS commands or by ROUTEs: face-nodes.md §3, "one path for all FAP
// sources") goes through a FaceAnimator of the default model, and the result into the Face's
// renderedFace (§2), which the Renderer draws. A Face whose FAPs did not change is not touched.
#pragma once
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "bifs/scene/scene_graph.hpp"
#include "visual/face/default_model.hpp"
#include "visual/face/face_animator.hpp"
#include "visual/face/rendered_face.hpp"

namespace m4f::compositor {

class SceneFaces {
 public:
  // The model must outlive this (default_face_model() lives for the program).
  explicit SceneFaces(const visual::face::FaceModel& model) : model_(&model) {}

  // Animates every Face of `graph`; fails only when the model cannot be animated or a node
  // cannot be written.
  systems::Result<void> update(bifs::SceneGraph& graph);

  // Warnings since the last call, each once per Face.
  std::vector<std::string> take_warnings();

 private:
  struct Animated {
    std::weak_ptr<bifs::Node> face;
    std::unique_ptr<visual::face::FaceAnimator> animator;
    std::unique_ptr<visual::face::RenderedFace> rendered;
    visual::FapFrame frame;
    bool drawn = false;
    bool warned_fdp = false;
    bool warned_rendered = false;
  };

  const visual::face::FaceModel* model_;
  std::uint64_t generation_ = 0;
  const bifs::SceneGraph* graph_ = nullptr;
  std::unordered_map<const bifs::Node*, Animated> faces_;
  std::vector<std::string> warnings_;
  std::vector<std::string> seen_warnings_;
};

}  // namespace m4f::compositor
