#include "visual/face/face_model.hpp"

namespace m4f::visual::face {

glm::vec3 FaceModel::feature_point(FeaturePointId id) const {
  const VertexRef& ref = feature_points[*feature_point_index(id)];
  return meshes[ref.mesh].positions[ref.vertex];
}

FeaturePointSet FaceModel::feature_point_set() const {
  FeaturePointSet set;
  for (const FeaturePointInfo& info : kFeaturePoints) {
    const glm::vec3 p = feature_point(info.id);
    set.set(info.id, bifs::Vec3f{p.x, p.y, p.z});
  }
  return set;
}

}  // namespace m4f::visual::face
