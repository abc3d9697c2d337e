#include "compositor/player/face_stage.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>

namespace m4f::compositor {

namespace {

using bifs::FieldValue;
using bifs::NodePtr;
using bifs::Vec3f;

systems::Result<NodePtr> make(bifs::SceneGraph& graph, std::string_view type,
                              std::vector<std::pair<std::string_view, FieldValue>> fields) {
  M4F_TRY_ASSIGN(NodePtr node, graph.create_node(type));
  for (auto& [name, value] : fields) {
    const auto index = node->field_index(name);
    if (!index) return systems::make_error(systems::Errc::Invalid, fmt::format("{} has no field {}", type, name));
    M4F_TRY(node->set(*index, std::move(value)));
  }
  return node;
}

// A direction turned about y by `yaw` radians, as the camera is.
Vec3f turned(float x, float y, float z, float yaw) {
  const float c = std::cos(yaw), s = std::sin(yaw);
  return {c * x + s * z, y, -s * x + c * z};
}

}  // namespace

systems::Result<std::unique_ptr<FaceStage>> FaceStage::create(const visual::face::FaceModel& model, FaceStageOptions options) {
  std::unique_ptr<FaceStage> stage(new FaceStage());
  M4F_TRY_ASSIGN(auto animator, visual::face::FaceAnimator::create(model));
  stage->animator_ = std::make_unique<visual::face::FaceAnimator>(std::move(animator));
  M4F_TRY_ASSIGN(auto rendered, visual::face::RenderedFace::create(stage->graph_, model));
  stage->rendered_ = std::make_unique<visual::face::RenderedFace>(std::move(rendered));

  // Frame the head from the chin to the top of the skull, the face centred.
  const glm::vec3 chin = model.feature_point({2, 1}), crown = model.feature_point({11, 4});
  const glm::vec3 centre((model.feature_point({3, 5}).x + model.feature_point({3, 6}).x) / 2, (chin.y + crown.y) / 2,
                         model.rig.head_pivot.z);
  const float height = (crown.y - chin.y) * 1.3f * options.framing;
  constexpr float kFieldOfView = 0.45f;
  const float distance = height / 2 / std::tan(kFieldOfView / 2);
  const float yaw = options.yaw_degrees * 3.14159265f / 180;
  const Vec3f eye = turned(0, 0, distance, yaw);
  bifs::SceneGraph& g = stage->graph_;
  M4F_TRY_ASSIGN(NodePtr viewpoint, make(g, "Viewpoint", {{"position", Vec3f{centre.x + eye.x, centre.y, centre.z + eye.z}},
                                                         {"orientation", bifs::Rotation{0, 1, 0, yaw}},
                                                         {"fieldOfView", kFieldOfView}}));
  M4F_TRY_ASSIGN(NodePtr navigation, make(g, "NavigationInfo", {{"headlight", false}}));
  M4F_TRY_ASSIGN(NodePtr background, make(g, "Background", {{"skyColor", std::vector<bifs::Color>{{0.23f, 0.25f, 0.29f}}}}));
  // A warm key light from the viewer's upper left, a cool fill from the right, a rim from behind.
  M4F_TRY_ASSIGN(NodePtr key, make(g, "DirectionalLight", {{"direction", turned(0.45f, -0.45f, -1, yaw)},
                                                          {"color", bifs::Color{1, 0.96f, 0.9f}},
                                                          {"intensity", 0.85f},
                                                          {"ambientIntensity", 0.35f}}));
  M4F_TRY_ASSIGN(NodePtr fill, make(g, "DirectionalLight", {{"direction", turned(-0.7f, -0.1f, -0.7f, yaw)},
                                                           {"color", bifs::Color{0.85f, 0.9f, 1}},
                                                           {"intensity", 0.35f}}));
  M4F_TRY_ASSIGN(NodePtr rim, make(g, "DirectionalLight", {{"direction", turned(0, -0.4f, 1, yaw)}, {"intensity", 0.3f}}));
  M4F_TRY_ASSIGN(stage->face_node_, make(g, "Face", {}));
  M4F_TRY_ASSIGN(NodePtr root, make(g, "Group", {{"children", std::vector<NodePtr>{background, navigation, viewpoint, key,
                                                                                  fill, rim, stage->face_node_}}}));
  bifs::SceneContent content;
  content.root = root;
  M4F_TRY(g.replace_scene(std::move(content)));

  M4F_TRY_ASSIGN(stage->context_, create_offscreen_context({options.backend, options.width, options.height}));
  M4F_TRY_ASSIGN(stage->renderer_, Renderer::create(*stage->context_));
  return stage;
}

systems::Result<Frame> FaceStage::render(const visual::FapFrame& frame, double time_seconds) {
  return draw(animator_->animate(frame), time_seconds);
}

systems::Result<Frame> FaceStage::render(const visual::face::FapValues& values, double time_seconds) {
  return draw(animator_->animate(values), time_seconds);
}

systems::Result<Frame> FaceStage::draw(const visual::face::DeformedFace& face, double time_seconds) {
  M4F_TRY(rendered_->write(graph_, *face_node_, face));
  M4F_TRY(renderer_->render(graph_, SceneLayout{context_->width(), context_->height(), false}));
  M4F_TRY_ASSIGN(const auto pixels, context_->read_rgba());
  return Frame{context_->width(), context_->height(), pixels, time_seconds};
}

}  // namespace m4f::compositor
