// The face model reader (read_face_model_glb) on arbitrary bytes: an Error or a model whose every
// index and feature point is in range, never a crash. What it reads must measure FAPU or fail
// cleanly.
#include <cstdint>
#include <cstdlib>
#include <span>

#include "visual/face/default_model.hpp"
#include "visual/fap/fapu.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace m4f::visual;
  face::FaceModelLimits limits;
  limits.max_vertices = 1u << 16;
  limits.max_triangles = 1u << 17;
  limits.max_texture_side = 512;
  auto model = face::read_face_model_glb(std::span(data, size), "fuzz.glb", limits);
  if (!model) return 0;
  for (const face::FaceMesh& mesh : model->meshes) {
    for (std::uint32_t index : mesh.triangles) {
      if (index >= mesh.positions.size()) std::abort();
    }
    if (mesh.normals.size() != mesh.positions.size()) std::abort();
  }
  (void)compute_fapu(model->feature_point_set());
  return 0;
}
