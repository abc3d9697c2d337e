// The glTF export: tinygltf reads the file, and each keyframe rebuilt from the file (the head
// node's turn applied to the neutral mesh plus that frame's morph target) is the animator's face.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <tiny_gltf.h>

#include "visual/face/default_model.hpp"
#include "visual/face/face_export.hpp"

namespace m4f::visual::face {
namespace {

namespace fs = std::filesystem;

template <class T>
const T* view_data(const tinygltf::Model& gltf, int view) {
  const auto& v = gltf.bufferViews[std::size_t(view)];
  return reinterpret_cast<const T*>(gltf.buffers[std::size_t(v.buffer)].data.data() + v.byteOffset);
}

// A sparse accessor of VEC3 deltas, made dense.
std::vector<glm::vec3> dense_deltas(const tinygltf::Model& gltf, int index) {
  const auto& accessor = gltf.accessors[std::size_t(index)];
  std::vector<glm::vec3> deltas(accessor.count, glm::vec3(0));
  if (!accessor.sparse.isSparse) return deltas;
  const auto* at = view_data<std::uint32_t>(gltf, accessor.sparse.indices.bufferView);
  const auto* values = view_data<glm::vec3>(gltf, accessor.sparse.values.bufferView);
  for (int k = 0; k < accessor.sparse.count; ++k) deltas[at[k]] = values[k];
  return deltas;
}

TEST(FaceExport, KeyframesRebuildTheAnimatedFace) {
  const FaceModel& model = default_face_model();
  auto animator = FaceAnimator::create(model);
  ASSERT_TRUE(animator) << animator.error().describe();
  const fs::path path = fs::temp_directory_path() / "m4face_face_export_test.glb";
  auto writer = FaceAnimationWriter::create(model, animator->interpretation().fapu(), path);
  ASSERT_TRUE(writer) << writer.error().describe();

  std::vector<FapValues> frames(3, FapValues{});
  frames[1][3] = 400;     // jaw open
  frames[1][49] = 20000;  // head turned 0.2 rad to the left
  frames[2][23] = 15000;  // the eyes look left, the head nods
  frames[2][24] = 15000;
  frames[2][48] = -8000;
  frames[2][19] = 500;
  std::vector<DeformedFace> faces;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    faces.push_back(animator->animate(frames[k]));
    ASSERT_TRUE((*writer)->add(double(k) / 25, frames[k], faces.back()));
  }
  auto summary = (*writer)->finish();
  ASSERT_TRUE(summary) << summary.error().describe();
  EXPECT_EQ(summary->frames, 3u);
  EXPECT_EQ(summary->bytes, fs::file_size(path));
  EXPECT_FALSE(fs::exists(fs::path(path).concat(".part")));

  // The library's tinygltf has no file access and leaves images to its caller.
  std::ifstream file(path, std::ios::binary);
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader([](tinygltf::Image*, int, std::string*, std::string*, int, int, const unsigned char*, int,
                           void*) { return true; },
                        nullptr);
  tinygltf::Model gltf;
  std::string error, warning;
  ASSERT_TRUE(loader.LoadBinaryFromMemory(&gltf, &error, &warning, bytes.data(), unsigned(bytes.size()))) << error;
  EXPECT_TRUE(warning.empty()) << warning;
  ASSERT_EQ(gltf.meshes.size(), model.meshes.size());
  ASSERT_EQ(gltf.animations.size(), 1u);
  const auto& rotation_channel = gltf.animations[0].channels[0];
  EXPECT_EQ(rotation_channel.target_path, "rotation");
  const auto& rotations = gltf.accessors[std::size_t(gltf.animations[0].samplers[0].output)];
  const auto* quaternions = view_data<float>(gltf, rotations.bufferView);
  const glm::vec3 pivot = model.rig.head_pivot;

  for (std::size_t k = 0; k < frames.size(); ++k) {
    const glm::quat q(quaternions[4 * k + 3], quaternions[4 * k], quaternions[4 * k + 1], quaternions[4 * k + 2]);
    const glm::mat3 turn = glm::mat3_cast(q);
    for (std::size_t m = 0; m < model.meshes.size(); ++m) {
      const auto& primitive = gltf.meshes[m].primitives[0];
      std::vector<glm::vec3> deltas(model.meshes[m].positions.size(), glm::vec3(0));
      if (!primitive.targets.empty()) {
        ASSERT_EQ(primitive.targets.size(), frames.size()) << model.meshes[m].name;
        deltas = dense_deltas(gltf, primitive.targets[k].at("POSITION"));
      }
      float worst = 0;
      for (std::size_t v = 0; v < deltas.size(); ++v) {
        const glm::vec3 rebuilt = pivot + turn * (model.meshes[m].positions[v] + deltas[v] - pivot);
        worst = std::max(worst, glm::distance(rebuilt, faces[k].meshes[m].positions[v]));
      }
      EXPECT_LT(worst, 1e-4f) << "frame " << k << " mesh " << model.meshes[m].name;
    }
  }
  fs::remove(path);
}

TEST(FaceExport, AnUnwritableFileIsAnIoError) {
  auto animator = FaceAnimator::create(default_face_model());
  ASSERT_TRUE(animator);
  auto writer = FaceAnimationWriter::create(default_face_model(), animator->interpretation().fapu(),
                                            "/nonexistent-folder/face.glb");
  ASSERT_FALSE(writer);
  EXPECT_EQ(writer.error().code, systems::Errc::Io);
  EXPECT_NE(writer.error().describe().find("/nonexistent-folder/face.glb"), std::string::npos);
}

}  // namespace
}  // namespace m4f::visual::face
