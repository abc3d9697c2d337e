#include "visual/face/default_model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <glm/geometric.hpp>

// tinygltf parses the container and the JSON; images are decoded here, with their size checked
// first, and nothing is read from files.
#define STBI_ONLY_PNG
#define STBI_ONLY_JPEG
#define STBI_NO_STDIO
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_NO_FS
#include <tiny_gltf.h>

namespace m4f::visual::face {

namespace detail {
extern const std::uint8_t kDefaultFaceGlb[];  // generated from visual/assets
extern const std::size_t kDefaultFaceGlbSize;
}  // namespace detail

namespace {

using systems::Errc;
using systems::Error;
using systems::Result;

constexpr std::array<std::string_view, kFacePartCount> kPartNames{"Skin",         "Hair",       "EyeballLeft", "EyeballRight",
                                                                  "TeethUpper",   "TeethLower", "Tongue",      "MouthCavity"};

// tinygltf's Value::Get asserts the value's kind; these return a null value instead.
const tinygltf::Value& member(const tinygltf::Value& value, const char* key) {
  static const tinygltf::Value null;
  return value.IsObject() ? value.Get(key) : null;
}
const tinygltf::Value& element(const tinygltf::Value& value, std::size_t index) {
  static const tinygltf::Value null;
  return value.IsArray() && index < value.ArrayLen() ? value.Get(int(index)) : null;
}

class Reader {
 public:
  Reader(const tinygltf::Model& gltf, std::string_view name, const FaceModelLimits& limits) : gltf_(gltf), name_(name), limits_(limits) {}

  Result<FaceModel> read() {
    FaceModel model;
    const tinygltf::Value& m4face = member(gltf_.extras, "m4face");
    if (!m4face.IsObject()) return fail("extras", "no m4face object");
    if (!member(m4face, "version").IsInt() || member(m4face, "version").Get<int>() != 1) return fail("extras.m4face.version", "not version 1");
    if (member(m4face, "name").IsString()) model.name = member(m4face, "name").Get<std::string>();
    if (gltf_.meshes.empty() || gltf_.meshes.size() > limits_.max_meshes) {
      return fail("meshes", fmt::format("{} meshes, expected 1 to {}", gltf_.meshes.size(), limits_.max_meshes));
    }
    const tinygltf::Value& parts = member(m4face, "parts");
    if (!parts.IsArray() || parts.ArrayLen() != gltf_.meshes.size()) return fail("extras.m4face.parts", "not one part name per mesh");
    for (std::size_t i = 0; i < gltf_.images.size(); ++i) {
      const tinygltf::Image& image = gltf_.images[i];
      if (image.width <= 0 || image.height <= 0 || (image.component != 3 && image.component != 4) || image.bits != 8 ||
          image.image.size() != std::size_t(image.width) * std::size_t(image.height) * std::size_t(image.component)) {
        return fail(fmt::format("images[{}]", i), "not a decoded 8-bit RGB or RGBA image");
      }
      model.textures.push_back({image.width, image.height, image.component, image.image});
    }
    for (std::size_t i = 0; i < gltf_.meshes.size(); ++i) {
      const std::string context = fmt::format("meshes[{}]", i);
      FaceMesh mesh;
      const tinygltf::Value& part = element(parts, i);
      const auto found = part.IsString() ? std::find(kPartNames.begin(), kPartNames.end(), part.Get<std::string>()) : kPartNames.end();
      if (found == kPartNames.end()) return fail(context, "an unknown part name");
      mesh.part = FacePart(found - kPartNames.begin());
      M4F_TRY(read_mesh(gltf_.meshes[i], context, mesh));
      model.meshes.push_back(std::move(mesh));
    }
    M4F_TRY(read_feature_points(member(m4face, "feature_points"), model));
    M4F_TRY(read_rig(member(m4face, "rig"), model.rig));
    return model;
  }

 private:
  Error fail(const std::string& context, const std::string& message) const {
    Error error = systems::make_error(Errc::Invalid, message, Error::kNoOffset, context);
    error.file = std::string(name_);
    return error;
  }

  static bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

  // The bytes of an accessor's elements, checked against its buffer view and buffer.
  struct Elements {
    const std::uint8_t* first = nullptr;
    std::size_t count = 0, stride = 0;
    int component = 0, components = 0;
  };
  Result<Elements> elements(int index, const std::string& context) const {
    if (index < 0 || std::size_t(index) >= gltf_.accessors.size()) return fail(context, "accessor index out of range");
    const tinygltf::Accessor& accessor = gltf_.accessors[std::size_t(index)];
    if (accessor.sparse.isSparse) return fail(context, "sparse accessors are not supported");
    if (accessor.bufferView < 0 || std::size_t(accessor.bufferView) >= gltf_.bufferViews.size()) return fail(context, "buffer view index out of range");
    const tinygltf::BufferView& view = gltf_.bufferViews[std::size_t(accessor.bufferView)];
    if (view.buffer < 0 || std::size_t(view.buffer) >= gltf_.buffers.size()) return fail(context, "buffer index out of range");
    const std::vector<unsigned char>& buffer = gltf_.buffers[std::size_t(view.buffer)].data;
    const int component_size = tinygltf::GetComponentSizeInBytes(std::uint32_t(accessor.componentType));
    const int components = tinygltf::GetNumComponentsInType(std::uint32_t(accessor.type));
    if (component_size <= 0 || components <= 0) return fail(context, "an unknown component or element type");
    const std::size_t element = std::size_t(component_size) * std::size_t(components);
    const std::size_t stride = view.byteStride == 0 ? element : view.byteStride;
    if (stride < element || accessor.count == 0) return fail(context, "bad stride or no elements");
    if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset) return fail(context, "buffer view past its buffer");
    if (accessor.byteOffset > view.byteLength || accessor.count > (view.byteLength - accessor.byteOffset) / stride + 1 ||
        accessor.byteOffset + (accessor.count - 1) * stride + element > view.byteLength) {
      return fail(context, "accessor past its buffer view");
    }
    return Elements{buffer.data() + view.byteOffset + accessor.byteOffset, accessor.count, stride, accessor.componentType, components};
  }

  Result<std::vector<glm::vec3>> floats3(int index, const std::string& context, bool allow_vec4 = false) const {
    M4F_TRY_ASSIGN(const Elements e, elements(index, context));
    if (e.component != TINYGLTF_COMPONENT_TYPE_FLOAT || !(e.components == 3 || (allow_vec4 && e.components == 4))) {
      return fail(context, "not float VEC3");
    }
    if (e.count > limits_.max_vertices) return fail(context, "too many vertices");
    std::vector<glm::vec3> out(e.count);
    for (std::size_t i = 0; i < e.count; ++i) {
      std::memcpy(&out[i], e.first + i * e.stride, sizeof(glm::vec3));
      if (!finite(out[i])) return fail(context, fmt::format("element {} is not finite", i));
    }
    return out;
  }

  Result<void> read_mesh(const tinygltf::Mesh& source, const std::string& context, FaceMesh& mesh) const {
    mesh.name = source.name;
    if (source.primitives.size() != 1) return fail(context, "not exactly one primitive");
    const tinygltf::Primitive& primitive = source.primitives[0];
    if (primitive.mode != TINYGLTF_MODE_TRIANGLES) return fail(context, "the primitive is not triangles");
    const auto attribute = [&](const char* name) {
      const auto it = primitive.attributes.find(name);
      return it == primitive.attributes.end() ? -1 : it->second;
    };
    if (attribute("POSITION") < 0 || attribute("NORMAL") < 0) return fail(context, "POSITION or NORMAL missing");
    M4F_TRY_ASSIGN(mesh.positions, floats3(attribute("POSITION"), context + ".POSITION"));
    M4F_TRY_ASSIGN(mesh.normals, floats3(attribute("NORMAL"), context + ".NORMAL"));
    const std::size_t n = mesh.positions.size();
    if (mesh.normals.size() != n) return fail(context, "NORMAL count differs from POSITION's");
    for (glm::vec3& normal : mesh.normals) {
      const float length = glm::length(normal);
      if (!(std::abs(length - 1) < 1e-3f)) return fail(context + ".NORMAL", "a normal is not unit length");
      normal /= length;
    }
    if (attribute("TEXCOORD_0") >= 0) {
      M4F_TRY_ASSIGN(const Elements e, elements(attribute("TEXCOORD_0"), context + ".TEXCOORD_0"));
      if (e.component != TINYGLTF_COMPONENT_TYPE_FLOAT || e.components != 2 || e.count != n) return fail(context + ".TEXCOORD_0", "not one float VEC2 per vertex");
      mesh.texcoords.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        glm::vec2 uv;
        std::memcpy(&uv, e.first + i * e.stride, sizeof uv);
        if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) return fail(context + ".TEXCOORD_0", "not finite");
        mesh.texcoords[i] = {uv.x, 1 - uv.y};
      }
    }
    if (attribute("COLOR_0") >= 0) {
      M4F_TRY_ASSIGN(const Elements e, elements(attribute("COLOR_0"), context + ".COLOR_0"));
      if (e.component != TINYGLTF_COMPONENT_TYPE_FLOAT || (e.components != 3 && e.components != 4) || e.count != n) {
        return fail(context + ".COLOR_0", "not one float VEC3 or VEC4 per vertex");
      }
      mesh.colors.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        std::memcpy(&mesh.colors[i], e.first + i * e.stride, sizeof(glm::vec3));
        if (!finite(mesh.colors[i])) return fail(context + ".COLOR_0", "not finite");
      }
    }
    M4F_TRY_ASSIGN(const Elements e, elements(primitive.indices, context + ".indices"));
    if (e.components != 1 || e.count % 3 != 0 || e.count / 3 > limits_.max_triangles) return fail(context + ".indices", "not a whole number of triangles within the limit");
    mesh.triangles.resize(e.count);
    for (std::size_t i = 0; i < e.count; ++i) {
      const std::uint8_t* at = e.first + i * e.stride;
      std::uint32_t index = 0;
      if (e.component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) {
        index = *at;
      } else if (e.component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
        std::uint16_t v;
        std::memcpy(&v, at, sizeof v);
        index = v;
      } else if (e.component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
        std::memcpy(&index, at, sizeof index);
      } else {
        return fail(context + ".indices", "not unsigned integers");
      }
      if (index >= n) return fail(context + ".indices", fmt::format("index {} out of range ({} vertices)", index, n));
      mesh.triangles[i] = index;
    }
    return read_material(primitive.material, context, mesh.material);
  }

  Result<void> read_material(int index, const std::string& context, FaceMaterial& material) const {
    if (index < 0) return {};
    if (std::size_t(index) >= gltf_.materials.size()) return fail(context, "material index out of range");
    const tinygltf::Material& source = gltf_.materials[std::size_t(index)];
    const auto& base = source.pbrMetallicRoughness.baseColorFactor;
    if (base.size() == 4) material.diffuse = {float(base[0]), float(base[1]), float(base[2])};
    const tinygltf::Value& ours = member(source.extras, "m4face");
    if (ours.IsObject()) {
      M4F_TRY_ASSIGN(material.diffuse, vec3(member(ours, "diffuse"), context + ".material.diffuse"));
      M4F_TRY_ASSIGN(material.specular, vec3(member(ours, "specular"), context + ".material.specular"));
      M4F_TRY_ASSIGN(material.shininess, number(member(ours, "shininess"), context + ".material.shininess"));
      M4F_TRY_ASSIGN(material.transparency, number(member(ours, "transparency"), context + ".material.transparency"));
    }
    if (!finite(material.diffuse) || !(material.shininess >= 0 && material.shininess <= 1) ||
        !(material.transparency >= 0 && material.transparency <= 1)) {
      return fail(context + ".material", "a value out of range");
    }
    const int texture = source.pbrMetallicRoughness.baseColorTexture.index;
    if (texture >= 0) {
      if (std::size_t(texture) >= gltf_.textures.size()) return fail(context + ".material", "texture index out of range");
      const int image = gltf_.textures[std::size_t(texture)].source;
      if (image < 0 || std::size_t(image) >= gltf_.images.size()) return fail(context + ".material", "image index out of range");
      material.texture = std::size_t(image);
    }
    return {};
  }

  Result<float> number(const tinygltf::Value& value, const std::string& context) const {
    if (!value.IsNumber()) return fail(context, "not a number");
    const double x = value.GetNumberAsDouble();
    if (!std::isfinite(x) || std::abs(x) > 1e9) return fail(context, "not a finite number");
    return float(x);
  }

  Result<glm::vec3> vec3(const tinygltf::Value& value, const std::string& context) const {
    if (!value.IsArray() || value.ArrayLen() != 3) return fail(context, "not three numbers");
    glm::vec3 out(0.0f);  // initialised: GCC -O3 cannot see that every element is assigned
    for (int k = 0; k < 3; ++k) {
      M4F_TRY_ASSIGN(out[k], number(element(value, std::size_t(k)), context));
    }
    return out;
  }

  Result<void> read_feature_points(const tinygltf::Value& points, FaceModel& model) const {
    if (!points.IsObject()) return fail("extras.m4face.feature_points", "not an object");
    for (std::size_t i = 0; i < kFeaturePointCount; ++i) {
      const std::string label = kFeaturePoints[i].id.label();
      const std::string context = "extras.m4face.feature_points." + label;
      const tinygltf::Value& ref = member(points, label.c_str());
      if (!ref.IsArray() || ref.ArrayLen() != 2 || !element(ref, 0).IsInt() || !element(ref, 1).IsInt()) return fail(context, "missing, or not [mesh, vertex]");
      const int mesh = element(ref, 0).Get<int>(), vertex = element(ref, 1).Get<int>();
      if (mesh < 0 || std::size_t(mesh) >= model.meshes.size() || vertex < 0 || std::size_t(vertex) >= model.meshes[std::size_t(mesh)].positions.size()) {
        return fail(context, "mesh or vertex out of range");
      }
      model.feature_points[i] = {std::uint32_t(mesh), std::uint32_t(vertex)};
    }
    return {};
  }

  Result<void> read_rig(const tinygltf::Value& rig, FaceRig& out) const {
    if (!rig.IsObject()) return fail("extras.m4face.rig", "not an object");
    M4F_TRY_ASSIGN(out.head_pivot, vec3(member(rig, "head_pivot"), "extras.m4face.rig.head_pivot"));
    M4F_TRY_ASSIGN(out.jaw_pivot, vec3(member(rig, "jaw_pivot"), "extras.m4face.rig.jaw_pivot"));
    const tinygltf::Value& centres = member(rig, "eyeball_centre");
    if (!centres.IsArray() || centres.ArrayLen() != 2) return fail("extras.m4face.rig.eyeball_centre", "not two points");
    for (int e = 0; e < 2; ++e) {
      M4F_TRY_ASSIGN(out.eyeball_centre[std::size_t(e)], vec3(element(centres, std::size_t(e)), "extras.m4face.rig.eyeball_centre"));
    }
    M4F_TRY_ASSIGN(out.eyeball_radius, number(member(rig, "eyeball_radius"), "extras.m4face.rig.eyeball_radius"));
    M4F_TRY_ASSIGN(out.iris_radius, number(member(rig, "iris_radius"), "extras.m4face.rig.iris_radius"));
    if (!(out.eyeball_radius > 0) || !(out.iris_radius > 0 && out.iris_radius < out.eyeball_radius)) {
      return fail("extras.m4face.rig", "eyeball or iris radius out of range");
    }
    return {};
  }

  const tinygltf::Model& gltf_;
  std::string_view name_;
  const FaceModelLimits& limits_;
};

// tinygltf's image hook: PNG or JPEG within the size limit, decoded to 8-bit RGB or RGBA.
bool decode_image(tinygltf::Image* image, const int, std::string* err, std::string*, int, int, const unsigned char* bytes, int size,
                  void* user) {
  const auto& limits = *static_cast<const FaceModelLimits*>(user);
  int width = 0, height = 0, channels = 0;
  if (stbi_info_from_memory(bytes, size, &width, &height, &channels) == 0 || width <= 0 || height <= 0 ||
      width > limits.max_texture_side || height > limits.max_texture_side) {
    if (err != nullptr) *err = "an image that is not PNG or JPEG, or too large";
    return false;
  }
  const int wanted = channels == 2 || channels == 4 ? 4 : 3;
  stbi_uc* pixels = stbi_load_from_memory(bytes, size, &width, &height, &channels, wanted);
  if (pixels == nullptr) {
    if (err != nullptr) *err = std::string("image decoding failed: ") + stbi_failure_reason();
    return false;
  }
  image->width = width;
  image->height = height;
  image->component = wanted;
  image->bits = 8;
  image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  image->image.assign(pixels, pixels + std::size_t(width) * std::size_t(height) * std::size_t(wanted));
  stbi_image_free(pixels);
  return true;
}

// tinygltf turns JSON into its values recursively, so a deeply nested document would exhaust the
// stack: the JSON chunk (glTF 2.0 §4.4.3, the first chunk after the 12-byte header) is measured
// first. Strings are skipped; whatever is malformed is left to tinygltf.
std::size_t json_depth(std::span<const std::uint8_t> glb) {
  if (glb.size() < 20) return 0;
  const std::size_t length = std::size_t(glb[12]) | std::size_t(glb[13]) << 8 | std::size_t(glb[14]) << 16 | std::size_t(glb[15]) << 24;
  const std::size_t end = std::min(glb.size(), 20 + length);
  std::size_t depth = 0, deepest = 0;
  bool in_string = false;
  for (std::size_t i = 20; i < end; ++i) {
    const std::uint8_t c = glb[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

constexpr std::size_t kMaxJsonDepth = 64;

}  // namespace

std::string_view face_part_name(FacePart part) { return kPartNames[std::size_t(part)]; }

Result<FaceModel> read_face_model_glb(std::span<const std::uint8_t> bytes, std::string_view name_for_errors, const FaceModelLimits& limits) {
  const auto failure = [&](Errc code, std::string message) {
    Error error = systems::make_error(code, std::move(message));
    error.file = std::string(name_for_errors);
    return error;
  };
  if (bytes.size() < 20) return failure(Errc::Truncated, "not a binary glTF file: too short");
  if (bytes.size() > 0xFFFFFFFFu) return failure(Errc::LimitExceeded, "larger than a binary glTF file can be");
  if (json_depth(bytes) > kMaxJsonDepth) return failure(Errc::LimitExceeded, fmt::format("JSON nested deeper than {} levels", kMaxJsonDepth));
  tinygltf::Model gltf;
  std::string err, warn;
  try {
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(&decode_image, const_cast<FaceModelLimits*>(&limits));
    if (!loader.LoadBinaryFromMemory(&gltf, &err, &warn, bytes.data(), unsigned(bytes.size()), "", tinygltf::REQUIRE_VERSION)) {
      return failure(Errc::Invalid, "not a valid binary glTF file: " + err.substr(0, 200));
    }
  } catch (const std::exception& e) {
    return failure(Errc::Invalid, std::string("not a valid binary glTF file: ") + e.what());
  }
  return Reader(gltf, name_for_errors, limits).read();
}

const FaceModel& default_face_model() {
  // The bytes are built in and the tests read them, so the empty model is never returned.
  static const FaceModel model = [] {
    auto read = read_face_model_glb({detail::kDefaultFaceGlb, detail::kDefaultFaceGlbSize}, "default_face.glb");
    return read ? std::move(read).value() : FaceModel{};
  }();
  return model;
}

}  // namespace m4f::visual::face
