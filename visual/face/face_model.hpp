// A face model in its neutral position (../shared/spec/fap-semantics.md §9: all muscles relaxed,
// eyelids tangent to the iris, pupils a third of the iris, lips closed, teeth touching, tongue
// flat): triangle meshes per part, the 84 MPEG-4 feature points as named vertices, and the
// pivots the FAP interpretation rotates about. Model units are those of the scene (the default
// model is in decimetres, so a default VRML viewpoint sees it); axes are the standard's: y up,
// gaze along +z, the face's left at +x.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "visual/fap/fapu.hpp"
#include "visual/fap/feature_points.hpp"

namespace m4f::visual::face {

// What a mesh is; the FAP interpretation moves each part its own way (skin by feature-point
// influence, eyeballs and teeth rigidly, the tongue by its own FAPs).
enum class FacePart : std::uint8_t {
  Skin,          // face, back of the head, ears, neck: one connected surface with lip and eye openings
  Hair,          // scalp or hair shell, moves with the head and the forehead
  EyeballLeft,   // sclera, iris and pupil of the face's left eye (+x)
  EyeballRight,
  TeethUpper,
  TeethLower,    // moves with the jaw
  Tongue,
  MouthCavity,   // the dark inside of the mouth, seen when the lips part
};
inline constexpr std::size_t kFacePartCount = 8;

// A sRGB image, rows top first, 3 or 4 channels.
struct FaceTexture {
  int width = 0, height = 0, channels = 3;
  std::vector<std::uint8_t> pixels;
};

struct FaceMaterial {
  glm::vec3 diffuse{0.8f};
  glm::vec3 specular{0.0f};
  float shininess = 0.2f;  // VRML97 Material.shininess, 0..1
  float transparency = 0;
  std::optional<std::size_t> texture;  // index into FaceModel::textures; modulates diffuse
};

struct FaceMesh {
  std::string name;
  FacePart part = FacePart::Skin;
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;            // one per position, unit length
  std::vector<glm::vec2> texcoords;          // one per position, or empty; s right, t up (VRML97 TextureCoordinate)
  std::vector<glm::vec3> colors;             // linear 0..1 per position, or empty; multiplies the material
  std::vector<std::uint32_t> triangles;      // counter-clockwise seen from outside, 3 indices each
  FaceMaterial material;
};

// A feature point as a vertex of one mesh.
struct VertexRef {
  std::uint32_t mesh = 0;
  std::uint32_t vertex = 0;
};

// Centres the rotational FAPs turn about, in model units.
struct FaceRig {
  glm::vec3 head_pivot{0};                 // feature point 7.1, top of the spine (FAPs 48–50)
  glm::vec3 jaw_pivot{0};                  // the jaw's hinge axis passes through it along x (FAPs 3, 14, 15)
  std::array<glm::vec3, 2> eyeball_centre{};  // [0] left (+x), [1] right (FAPs 23–30)
  float eyeball_radius = 0;
  float iris_radius = 0;   // on the eyeball surface; the pupil is a third of the iris diameter
};

struct FaceModel {
  std::string name;
  std::vector<FaceMesh> meshes;
  std::vector<FaceTexture> textures;
  // kFeaturePoints order (2.1 … 11.6); every one of the 84 is a vertex of some mesh.
  std::array<VertexRef, kFeaturePointCount> feature_points{};
  FaceRig rig;

  glm::vec3 feature_point(FeaturePointId id) const;  // precondition: a defined label
  FeaturePointSet feature_point_set() const;
};

}  // namespace m4f::visual::face
