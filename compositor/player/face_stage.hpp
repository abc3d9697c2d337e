// The face on its own: the default (or any) face model animated by FAP frames and drawn in a
// small scene of its own (a Viewpoint framing the head, key and fill lights, a plain background),
// as `m4face face play` and `face sheet` show it. The face goes through the same path as a Face
// node of a scene: FaceAnimator → renderedFace → Renderer.
#pragma once
#include <cstdint>
#include <memory>

#include "bifs/scene/scene_graph.hpp"
#include "compositor/backend/offscreen_context.hpp"
#include "compositor/output/frame_sink.hpp"
#include "compositor/render/renderer.hpp"
#include "visual/face/face_animator.hpp"
#include "visual/face/rendered_face.hpp"

namespace m4f::compositor {

struct FaceStageOptions {
  std::uint32_t width = 640;
  std::uint32_t height = 480;
  Backend backend = Backend::OsMesa;
  float yaw_degrees = 0;  // the camera's turn about the head, toward the face's left
  float framing = 1.0f;   // > 1 shows more around the head
};

class FaceStage {
 public:
  // The model must outlive the stage.
  static systems::Result<std::unique_ptr<FaceStage>> create(const visual::face::FaceModel& model, FaceStageOptions options = {});

  // Animates and draws one frame; the pixels stay valid until the next call.
  systems::Result<Frame> render(const visual::FapFrame& frame, double time_seconds = 0);
  systems::Result<Frame> render(const visual::face::FapValues& values, double time_seconds = 0);

  visual::face::FaceAnimator& animator() { return *animator_; }
  bifs::SceneGraph& graph() { return graph_; }
  std::uint32_t width() const { return context_->width(); }
  std::uint32_t height() const { return context_->height(); }

 private:
  FaceStage() = default;
  systems::Result<Frame> draw(const visual::face::DeformedFace& face, double time_seconds);

  bifs::SceneGraph graph_;
  bifs::NodePtr face_node_;
  std::unique_ptr<visual::face::FaceAnimator> animator_;
  std::unique_ptr<visual::face::RenderedFace> rendered_;
  std::unique_ptr<OffscreenContext> context_;
  std::unique_ptr<Renderer> renderer_;
};

}  // namespace m4f::compositor
