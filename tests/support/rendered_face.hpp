// Reading back what the face animator wrote into a Face node's renderedFace, for tests.
#pragma once

#include <optional>
#include <string_view>

#include <glm/vec3.hpp>

#include "bifs/scene/scene_graph.hpp"
#include "visual/fap/feature_points.hpp"

namespace m4f::test {

// Feature point `point` of the default model as the Face DEF'd `face_name` in `graph` shows it
// now; nullopt (with a test failure) when the Face or its renderedFace is not there.
std::optional<glm::vec3> rendered_feature_point(const bifs::SceneGraph& graph, std::string_view face_name,
                                                visual::FeaturePointId point);

}  // namespace m4f::test
