// m4face's default face model, and the reader of face models stored as binary glTF 2.0 (.glb,
// ISO/IEC 12113:2022; the glTF 2.0 specification of the Khronos Group).
//
// The layout (written by visual/assets/face_model_generator.cpp, docs/DECISIONS.md "Face model"):
// * one glTF mesh per FaceMesh, in FaceModel::meshes order, each with one triangle primitive:
//   POSITION and NORMAL (float VEC3), optionally TEXCOORD_0 (float VEC2, glTF's top-left image
//   origin; FaceMesh::texcoords has t up, as VRML) and COLOR_0 (float VEC3 or VEC4, alpha
//   ignored), indices of 8, 16 or 32 bits; a node per mesh, named as it, for other viewers;
// * the primitive's material: extras.m4face {diffuse, specular, shininess, transparency} (the
//   VRML97 Material fields), else the PBR baseColorFactor; baseColorTexture's image is the
//   FaceMaterial's texture (PNG or JPEG);
// * the root's extras.m4face: {"version": 1, "name", "parts": [FacePart name per mesh],
//   "feature_points": {"2.1": [mesh, vertex], … all 84}, "rig": {"head_pivot": [x,y,z],
//   "jaw_pivot": [x,y,z], "eyeball_centre": [[left], [right]], "eyeball_radius", "iris_radius"}}.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "systems/core/result.hpp"
#include "visual/face/face_model.hpp"

namespace m4f::visual::face {

// Bounds on what a .glb may ask the reader to allocate.
struct FaceModelLimits {
  std::size_t max_meshes = 64;
  std::size_t max_vertices = 1u << 20;   // per mesh
  std::size_t max_triangles = 1u << 21;  // per mesh
  int max_texture_side = 4096;
};

// The neutral head m4face ships (visual/assets): built into the library, read on first use,
// thread-safe. It has all 84 feature points and the eight parts.
const FaceModel& default_face_model();

// Reads and checks a face model: every count, index, feature point and number. `name_for_errors`
// names the input in an Error.
systems::Result<FaceModel> read_face_model_glb(std::span<const std::uint8_t> bytes, std::string_view name_for_errors,
                                               const FaceModelLimits& limits = {});

std::string_view face_part_name(FacePart part);

}  // namespace m4f::visual::face
