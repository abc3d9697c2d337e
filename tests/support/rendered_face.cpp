#include "tests/support/rendered_face.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "visual/face/default_model.hpp"

namespace m4f::test {

std::optional<glm::vec3> rendered_feature_point(const bifs::SceneGraph& graph, std::string_view face_name,
                                                visual::FeaturePointId point) {
  const bifs::NodePtr face = graph.find_by_name(face_name);
  const auto* rendered = face ? face->get_if<std::vector<bifs::NodePtr>>("renderedFace") : nullptr;
  if (rendered == nullptr || rendered->size() != 1) {
    ADD_FAILURE() << "no Face " << face_name << " with one renderedFace node";
    return std::nullopt;
  }
  const auto* shapes = rendered->front()->get_if<std::vector<bifs::NodePtr>>("children");
  const auto& model = visual::face::default_face_model();
  const visual::face::VertexRef ref = model.feature_points[*visual::feature_point_index(point)];
  if (shapes == nullptr || shapes->size() != model.meshes.size()) {
    ADD_FAILURE() << "renderedFace of " << face_name << " does not hold the model's meshes";
    return std::nullopt;
  }
  const bifs::NodePtr geometry = *(*shapes)[ref.mesh]->get_if<bifs::NodePtr>("geometry");
  const bifs::NodePtr coordinate = *geometry->get_if<bifs::NodePtr>("coord");
  const bifs::Vec3f p = coordinate->get_if<std::vector<bifs::Vec3f>>("point")->at(ref.vertex);
  return glm::vec3(p.x, p.y, p.z);
}

}  // namespace m4f::test
