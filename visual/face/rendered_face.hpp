// Writes an animated face into a Face node's renderedFace field (face-nodes.md §2: "the scene graph
// of the face after it is rendered"), so the compositor draws it like any geometry: one Transform
// holding a Shape per model mesh, an IndexedFaceSet with its Coordinate, Normal,
// TextureCoordinate and Color, and a Material (plus a PixelTexture for textured meshes). The
// nodes are built once; each frame replaces only the points and normals.
#pragma once
#include <cstdint>
#include <vector>

#include "bifs/scene/scene_graph.hpp"
#include "systems/core/result.hpp"
#include "visual/face/face_model.hpp"
#include "visual/face/fap_interpretation.hpp"

namespace m4f::visual::face {

class RenderedFace {
 public:
  // Builds the nodes for `model` in `graph` (they are not in the scene until write()).
  static systems::Result<RenderedFace> create(bifs::SceneGraph& graph, const FaceModel& model);

  // Puts `face` into `face_node`'s renderedFace, replacing whatever a scene sent there; the
  // first call (or one after the field was changed by someone else) sets the field itself.
  systems::Result<void> write(bifs::SceneGraph& graph, bifs::Node& face_node, const DeformedFace& face);

  const bifs::NodePtr& root() const { return root_; }

 private:
  struct MeshNodes {
    bifs::NodePtr coordinate, normal;
  };
  bifs::NodePtr root_;
  std::vector<MeshNodes> meshes_;
  std::size_t point_field_ = 0, vector_field_ = 0;
};

}  // namespace m4f::visual::face
