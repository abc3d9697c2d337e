// The default face model (visual/face/default_model.hpp): a neutral face as
// ../shared/spec/fap-semantics.md §9 defines it, its 84 feature points, the FAPU measured on them
// (§4), and the .glb reader's checks.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "visual/face/default_model.hpp"
#include "visual/fap/fapu.hpp"

namespace m4f::visual::face {
namespace {

glm::vec3 point(const FaceModel& model, const char* label) { return model.feature_point(*parse_feature_point(label)); }
const VertexRef& ref(const FaceModel& model, const char* label) {
  return model.feature_points[*feature_point_index(*parse_feature_point(label))];
}
const FaceMesh& mesh_of(const FaceModel& model, FacePart part) {
  for (const FaceMesh& mesh : model.meshes) {
    if (mesh.part == part) return mesh;
  }
  static const FaceMesh none;
  ADD_FAILURE() << "no " << face_part_name(part);
  return none;
}

std::vector<std::uint8_t> glb_file() {
  std::ifstream in(M4FACE_FACE_MODEL_GLB, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

double signed_volume(const FaceMesh& mesh) {
  double volume = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); t += 3) {
    const glm::dvec3 a = mesh.positions[mesh.triangles[t]], b = mesh.positions[mesh.triangles[t + 1]], c = mesh.positions[mesh.triangles[t + 2]];
    volume += glm::dot(a, glm::cross(b, c)) / 6;
  }
  return volume;
}

TEST(DefaultFaceModel, HasEveryPartOnceInOrder) {
  const FaceModel& model = default_face_model();
  ASSERT_EQ(model.meshes.size(), kFacePartCount);
  for (std::size_t i = 0; i < kFacePartCount; ++i) {
    EXPECT_EQ(model.meshes[i].part, FacePart(i));
    EXPECT_EQ(model.meshes[i].name, face_part_name(FacePart(i)));
  }
  ASSERT_EQ(model.textures.size(), 1u);
  EXPECT_EQ(mesh_of(model, FacePart::Skin).material.texture, std::optional<std::size_t>(0));
  EXPECT_EQ(model.textures[0].pixels.size(), std::size_t(model.textures[0].width * model.textures[0].height * model.textures[0].channels));
}

TEST(DefaultFaceModel, MeshesAreDenseWellFormedAndFaceOutward) {
  const FaceModel& model = default_face_model();
  std::size_t total = 0;
  for (const FaceMesh& mesh : model.meshes) {
    SCOPED_TRACE(mesh.name);
    total += mesh.positions.size();
    ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
    EXPECT_TRUE(mesh.texcoords.empty() || mesh.texcoords.size() == mesh.positions.size());
    EXPECT_TRUE(mesh.colors.empty() || mesh.colors.size() == mesh.positions.size());
    for (const glm::vec3& n : mesh.normals) ASSERT_NEAR(glm::length(n), 1.0f, 1e-4f);
    ASSERT_EQ(mesh.triangles.size() % 3, 0u);
    for (std::uint32_t index : mesh.triangles) ASSERT_LT(index, mesh.positions.size());
    // Counter-clockwise seen from outside: the enclosed volume is positive, except for the
    // mouth cavity, which is seen from inside.
    if (mesh.part == FacePart::MouthCavity) {
      EXPECT_LT(signed_volume(mesh), 0);
    } else {
      EXPECT_GT(signed_volume(mesh), 0);
    }
  }
  EXPECT_GE(total, 5000u);
  EXPECT_GE(mesh_of(model, FacePart::Skin).positions.size(), 10000u);
}

TEST(DefaultFaceModel, IsAHeadInDecimetres) {
  const FaceModel& model = default_face_model();
  const float chin_to_crown = point(model, "11.4").y - point(model, "2.1").y;
  EXPECT_NEAR(chin_to_crown, 2.3f, 0.15f);
  EXPECT_GT(point(model, "9.3").z, point(model, "11.6").z + 1.8f);  // nose tip well in front of the back of the skull
  EXPECT_GT(point(model, "11.5").y, point(model, "11.4").y);        // hair over the skull
}

TEST(DefaultFaceModel, FapuAreMeasuredOnTheStandardsPairs) {
  const FaceModel& model = default_face_model();
  auto computed = compute_fapu(model.feature_point_set());
  ASSERT_TRUE(computed) << computed.error().describe();
  for (const FapuMeasurement& m : computed->measurements) EXPECT_FALSE(m.fallback) << m.from.label() << " " << m.to.label();
  const auto base = [&](std::size_t i) { return computed->measurements[i].base; };
  const double irisd = base(0), es = base(1), ens = base(2), mns = base(3), mw = base(4);
  EXPECT_GT(es, 0.6);
  EXPECT_LT(es, 0.7);
  EXPECT_NEAR(irisd, 2 * model.rig.iris_radius, 0.02 * irisd);
  EXPECT_GT(ens, 0.5 * es);
  EXPECT_LT(ens, 0.9 * es);
  EXPECT_GT(mns, 0.2 * es);
  EXPECT_LT(mns, 0.5 * es);
  EXPECT_GT(mw, 0.6 * es);
  EXPECT_LT(mw, 1.0 * es);
  EXPECT_GT(irisd, 0.12 * es);
  EXPECT_LT(irisd, 0.2 * es);
  EXPECT_DOUBLE_EQ(computed->fapu.es, es / kFapuDivisor);
}

TEST(DefaultFaceModel, EyelidsTouchTheIrisAndThePupilIsAThirdOfIt) {
  const FaceModel& model = default_face_model();
  for (int e = 0; e < 2; ++e) {
    SCOPED_TRACE(e == 0 ? "left" : "right");
    const glm::vec3 centre = model.rig.eyeball_centre[std::size_t(e)];
    const glm::vec3 upper = point(model, e == 0 ? "3.1" : "3.2"), lower = point(model, e == 0 ? "3.3" : "3.4");
    // Seen from the front the iris is a disc of iris_radius about the gaze axis; the lids touch it.
    EXPECT_NEAR(upper.y - centre.y, model.rig.iris_radius, 0.02f * model.rig.iris_radius);
    EXPECT_NEAR(centre.y - lower.y, model.rig.iris_radius, 0.02f * model.rig.iris_radius);
    const glm::vec3 pupil = point(model, e == 0 ? "3.5" : "3.6");
    EXPECT_NEAR(glm::distance(pupil, centre), model.rig.eyeball_radius, 1e-5f);
    EXPECT_NEAR(pupil.x, centre.x, 1e-6f);
    EXPECT_NEAR(pupil.y, centre.y, 1e-6f);
    const FaceMesh& eyeball = mesh_of(model, e == 0 ? FacePart::EyeballLeft : FacePart::EyeballRight);
    ASSERT_EQ(eyeball.colors.size(), eyeball.positions.size());
    const glm::vec3 black = eyeball.colors[ref(model, e == 0 ? "3.5" : "3.6").vertex];
    const glm::vec3 white = eyeball.colors.back();  // the back pole
    float pupil_radius = 0, iris_radius = 0;
    for (std::size_t v = 0; v < eyeball.positions.size(); ++v) {
      const glm::vec3 d = eyeball.positions[v] - centre;
      if (d.z <= 0) continue;
      const float radial = std::hypot(d.x, d.y);
      if (eyeball.colors[v] == black) pupil_radius = std::max(pupil_radius, radial);
      if (eyeball.colors[v] != white) iris_radius = std::max(iris_radius, radial);
    }
    EXPECT_NEAR(iris_radius, model.rig.iris_radius, 1e-4f);
    EXPECT_NEAR(pupil_radius, model.rig.iris_radius / 3, 1e-4f);
  }
}

TEST(DefaultFaceModel, LipsAreClosedButSeparate) {
  const FaceModel& model = default_face_model();
  EXPECT_LT(glm::distance(point(model, "2.2"), point(model, "2.3")), 1e-5f);
  const VertexRef upper = ref(model, "2.2"), lower = ref(model, "2.3");
  ASSERT_EQ(upper.mesh, lower.mesh);
  ASSERT_NE(upper.vertex, lower.vertex);
  // Each contact vertex belongs to its own lip: its triangles lie on its side of the contact line.
  const FaceMesh& skin = model.meshes[upper.mesh];
  const float line = skin.positions[upper.vertex].y;
  int above = 0, below = 0;
  for (std::size_t t = 0; t < skin.triangles.size(); t += 3) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = skin.triangles[t + std::size_t(k)];
      if (v != upper.vertex && v != lower.vertex) continue;
      const float centroid = (skin.positions[skin.triangles[t]].y + skin.positions[skin.triangles[t + 1]].y + skin.positions[skin.triangles[t + 2]].y) / 3;
      if (v == upper.vertex) {
        EXPECT_GT(centroid, line);
        ++above;
      } else {
        EXPECT_LT(centroid, line);
        ++below;
      }
    }
  }
  EXPECT_GT(above, 0);
  EXPECT_GT(below, 0);
  // The lip line is level with the corners.
  EXPECT_NEAR(point(model, "2.4").y, point(model, "2.2").y, 0.01f);
}

TEST(DefaultFaceModel, TeethTouchAndTheTongueTipIsAtTheirBoundary) {
  const FaceModel& model = default_face_model();
  EXPECT_EQ(model.meshes[ref(model, "9.10").mesh].part, FacePart::TeethUpper);
  EXPECT_EQ(model.meshes[ref(model, "9.11").mesh].part, FacePart::TeethLower);
  EXPECT_LT(glm::distance(point(model, "9.10"), point(model, "9.11")), 1e-5f);
  EXPECT_GT(point(model, "9.8").y, point(model, "9.10").y);
  EXPECT_LT(point(model, "9.9").y, point(model, "9.11").y);
  EXPECT_EQ(model.meshes[ref(model, "6.1").mesh].part, FacePart::Tongue);
  EXPECT_NEAR(point(model, "6.1").y, point(model, "9.11").y, 0.005f);
  EXPECT_LT(point(model, "6.1").z, point(model, "9.11").z);  // behind the teeth
  EXPECT_LT(point(model, "9.10").z, point(model, "2.2").z);  // and they behind the lips
}

TEST(DefaultFaceModel, LeftIsPlusXAndTheFaceIsSymmetric) {
  const FaceModel& model = default_face_model();
  const char* pairs[][2] = {{"2.4", "2.5"},   {"2.6", "2.7"},   {"2.8", "2.9"},   {"2.11", "2.12"}, {"2.13", "2.14"}, {"3.1", "3.2"},
                            {"3.3", "3.4"},   {"3.5", "3.6"},   {"3.7", "3.12"},  {"3.11", "3.8"},  {"3.9", "3.10"},  {"3.13", "3.14"},
                            {"4.1", "4.2"},   {"4.3", "4.4"},   {"4.5", "4.6"},   {"5.1", "5.2"},   {"5.3", "5.4"},   {"6.3", "6.4"},
                            {"8.3", "8.4"},   {"8.5", "8.6"},   {"8.7", "8.8"},   {"8.10", "8.9"},  {"9.1", "9.2"},   {"9.5", "9.4"},
                            {"9.7", "9.6"},   {"9.13", "9.14"}, {"10.1", "10.2"}, {"10.3", "10.4"}, {"10.5", "10.6"}, {"10.7", "10.8"},
                            {"10.9", "10.10"}, {"11.3", "11.2"}};
  for (const auto& [left, right] : pairs) {
    SCOPED_TRACE(std::string(left) + " / " + right);
    const glm::vec3 l = point(model, left), r = point(model, right);
    EXPECT_GT(l.x, r.x);
    EXPECT_GT(l.x, 0);
    EXPECT_NEAR(l.x, -r.x, 3e-3f);
    EXPECT_NEAR(l.y, r.y, 3e-3f);
    EXPECT_NEAR(l.z, r.z, 3e-3f);
  }
  for (const char* middle : {"2.1", "2.2", "2.3", "2.10", "6.1", "6.2", "7.1", "8.1", "8.2", "9.3", "9.8", "9.9", "9.10", "9.11", "9.12",
                             "9.15", "11.1", "11.4", "11.5", "11.6"}) {
    EXPECT_NEAR(point(model, middle).x, 0, 3e-3f) << middle;
  }
  // Each left and right point is a different vertex, and so are the two lids of one eye.
  EXPECT_NE(point(model, "3.1"), point(model, "3.3"));
}

TEST(DefaultFaceModel, RigPivotsSitWhereTheFapsTurn) {
  const FaceModel& model = default_face_model();
  EXPECT_EQ(model.rig.head_pivot, point(model, "7.1"));
  EXPECT_GT(model.rig.eyeball_centre[0].x, 0);
  EXPECT_LT(model.rig.eyeball_centre[1].x, 0);
  // The jaw hinges in front of the ears and below their tops, above the chin.
  EXPECT_GT(model.rig.jaw_pivot.z, point(model, "10.3").z);
  EXPECT_LT(model.rig.jaw_pivot.y, point(model, "10.1").y);
  EXPECT_GT(model.rig.jaw_pivot.y, point(model, "2.1").y);
  EXPECT_LT(model.rig.head_pivot.y, model.rig.jaw_pivot.y);
}

TEST(FaceModelGlb, TheInstalledFileIsTheBuiltInModel) {
  const std::vector<std::uint8_t> bytes = glb_file();
  ASSERT_FALSE(bytes.empty()) << M4FACE_FACE_MODEL_GLB;
  auto read = read_face_model_glb(bytes, "default_face.glb");
  ASSERT_TRUE(read) << read.error().describe();
  const FaceModel& built_in = default_face_model();
  ASSERT_EQ(read->meshes.size(), built_in.meshes.size());
  for (std::size_t i = 0; i < read->meshes.size(); ++i) {
    EXPECT_EQ(read->meshes[i].positions, built_in.meshes[i].positions);
    EXPECT_EQ(read->meshes[i].triangles, built_in.meshes[i].triangles);
    EXPECT_EQ(read->meshes[i].texcoords, built_in.meshes[i].texcoords);
  }
  for (std::size_t i = 0; i < kFeaturePointCount; ++i) {
    EXPECT_EQ(read->feature_points[i].mesh, built_in.feature_points[i].mesh);
    EXPECT_EQ(read->feature_points[i].vertex, built_in.feature_points[i].vertex);
  }
  EXPECT_EQ(read->textures[0].pixels, built_in.textures[0].pixels);
}

// The JSON chunk of a .glb with `from` replaced by `to` (same length, so the chunk sizes hold).
std::vector<std::uint8_t> with_json_edit(std::vector<std::uint8_t> bytes, const std::string& from, const std::string& to) {
  const std::string text(bytes.begin(), bytes.end());
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  EXPECT_EQ(from.size(), to.size());
  if (at != std::string::npos) std::copy(to.begin(), to.end(), bytes.begin() + std::ptrdiff_t(at));
  return bytes;
}

TEST(FaceModelGlb, BadInputIsAnErrorNamingTheProblem) {
  const std::vector<std::uint8_t> bytes = glb_file();
  ASSERT_FALSE(bytes.empty());
  const auto message = [](const std::vector<std::uint8_t>& input) {
    auto read = read_face_model_glb(input, "bad.glb");
    EXPECT_FALSE(read);
    return read ? std::string() : read.error().describe();
  };
  EXPECT_NE(message(with_json_edit(bytes, "\"2.1\":", "\"2.0\":")).find("feature_points.2.1"), std::string::npos);
  EXPECT_NE(message(with_json_edit(bytes, "\"Skin\",\"Hair\"", "\"Skin\",\"Fur!\"")).find("unknown part"), std::string::npos);
  EXPECT_NE(message(with_json_edit(bytes, "\"version\":1", "\"version\":2")).find("version"), std::string::npos);
  EXPECT_NE(message(std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + 100)).find("bad.glb"), std::string::npos);
  EXPECT_NE(message({}).find("bad.glb"), std::string::npos);
}

TEST(FaceModelGlb, DeeplyNestedJsonIsRefusedBeforeParsing) {
  std::string json(100000, '[');
  json += std::string(100000, ']');
  std::vector<std::uint8_t> glb;
  const auto u32 = [&](std::uint32_t x) {
    for (int k = 0; k < 4; ++k) glb.push_back(std::uint8_t(x >> (8 * k)));
  };
  u32(0x46546C67);
  u32(2);
  u32(std::uint32_t(20 + json.size()));
  u32(std::uint32_t(json.size()));
  u32(0x4E4F534A);
  glb.insert(glb.end(), json.begin(), json.end());
  auto read = read_face_model_glb(glb, "deep.glb");
  ASSERT_FALSE(read);
  EXPECT_EQ(read.error().code, systems::Errc::LimitExceeded);
}

// Found by fuzz_face_model: tinygltf asserts when asked for a member of a value that is no object.
TEST(FaceModelGlb, AMaterialWithoutExtrasTakesItsBaseColour) {
  const std::vector<std::uint8_t> bytes = glb_file();
  ASSERT_FALSE(bytes.empty());
  auto read = read_face_model_glb(with_json_edit(bytes, "\"extras\":{\"m4face\":{\"diffuse\"", "\"extrax\":{\"m4face\":{\"diffuse\""), "edited.glb");
  ASSERT_TRUE(read) << read.error().describe();
  EXPECT_EQ(read->meshes[0].material.specular, glm::vec3(0));
}

TEST(FaceModelGlb, CutOrFlippedFilesNeverCrash) {
  const std::vector<std::uint8_t> bytes = glb_file();
  ASSERT_FALSE(bytes.empty());
  for (std::size_t cut : {std::size_t(12), std::size_t(20), bytes.size() / 3, bytes.size() / 2, bytes.size() - 4}) {
    EXPECT_FALSE(read_face_model_glb(std::span(bytes.data(), cut), "cut.glb")) << cut;
  }
  for (std::size_t at = 20; at < bytes.size(); at += bytes.size() / 97) {
    std::vector<std::uint8_t> flipped = bytes;
    flipped[at] ^= 0x5A;
    (void)read_face_model_glb(flipped, "flipped.glb");  // an Error or a model, never a crash
  }
}

}  // namespace
}  // namespace m4f::visual::face
