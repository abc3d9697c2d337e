#include "visual/face/face_export.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

#include <fmt/format.h>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace m4f::visual::face {

namespace {

using nlohmann::ordered_json;
using systems::Errc;
using systems::make_error;

// glTF 2.0 §3.6.2 component types, §3.7.2 GLB chunk types.
constexpr int kFloat = 5126;
constexpr int kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962;  // bufferView targets (§5.11.4): vertex attributes, indices
constexpr int kElementArrayBuffer = 34963;
constexpr std::uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr std::uint32_t kJsonChunk = 0x4E4F534A;
constexpr std::uint32_t kBinChunk = 0x004E4942;

}  // namespace

struct FaceAnimationWriter::State {
  const FaceModel* model = nullptr;
  FapuValues fapu;
  std::filesystem::path path, temporary;
  std::FILE* binary = nullptr;
  std::uint64_t length = 0;
  ordered_json views = ordered_json::array();
  ordered_json accessors = ordered_json::array();
  struct Mesh {
    ordered_json attributes;
    int indices = -1;
    // Each frame's POSITION and NORMAL target accessors, entered in the file only for a mesh
    // that moved in some frame.
    std::vector<std::pair<ordered_json, ordered_json>> targets;
    bool moved = false;
  };
  std::vector<Mesh> meshes;
  std::vector<int> images;  // bufferView of each texture's PNG
  std::vector<float> times;
  std::vector<glm::quat> turns;
  std::uint64_t moved_vertices = 0;
  float position_epsilon = 0;

  ~State() {
    if (binary != nullptr) {
      std::fclose(binary);
      std::error_code ignored;
      std::filesystem::remove(temporary, ignored);
    }
  }

  systems::Error io_error(const std::filesystem::path& file, const char* what) const {
    return make_error(Errc::Io, fmt::format("{}: {}: {}", file.string(), what, std::strerror(errno)));
  }

  // Appends bytes to the binary chunk, 4-byte aligned, as one bufferView; `target` tells viewers
  // the vertex and index data (0: none, as for animation and sparse data).
  systems::Result<int> view(const void* bytes, std::size_t size, int target = 0) {
    static constexpr std::array<std::uint8_t, 3> kPad{};
    if (size > 0 && std::fwrite(bytes, 1, size, binary) != size) return io_error(temporary, "cannot write");
    const std::size_t padding = (4 - size % 4) % 4;
    if (padding > 0 && std::fwrite(kPad.data(), 1, padding, binary) != padding) return io_error(temporary, "cannot write");
    views.push_back({{"buffer", 0}, {"byteOffset", length}, {"byteLength", size}});
    if (target != 0) views.back()["target"] = target;
    length += size + padding;
    return int(views.size() - 1);
  }

  template <class T>
  systems::Result<int> view(const std::vector<T>& items, int target = 0) {
    return view(items.data(), items.size() * sizeof(T), target);
  }

  int accessor(ordered_json description) {
    accessors.push_back(std::move(description));
    return int(accessors.size() - 1);
  }

  static std::pair<ordered_json, ordered_json> bounds(const std::vector<glm::vec3>& points) {
    glm::vec3 low(std::numeric_limits<float>::max()), high(std::numeric_limits<float>::lowest());
    for (const glm::vec3& p : points) {
      low = glm::min(low, p);
      high = glm::max(high, p);
    }
    if (points.empty()) low = high = glm::vec3(0);
    return {ordered_json::array({low.x, low.y, low.z}), ordered_json::array({high.x, high.y, high.z})};
  }
};

FaceAnimationWriter::FaceAnimationWriter(std::unique_ptr<State> state) : state_(std::move(state)) {}
FaceAnimationWriter::~FaceAnimationWriter() = default;

systems::Result<std::unique_ptr<FaceAnimationWriter>> FaceAnimationWriter::create(const FaceModel& model,
                                                                                 const FapuValues& fapu,
                                                                                 std::filesystem::path path) {
  auto state = std::make_unique<State>();
  state->model = &model;
  state->fapu = fapu;
  state->path = path;
  state->temporary = path;
  state->temporary += ".part";
  state->binary = std::fopen(state->temporary.c_str(), "wb");
  if (state->binary == nullptr) return state->io_error(state->temporary, "cannot create");
  // Moves below a millionth of the face's width are float noise of the head's turn undone.
  state->position_epsilon = float(fapu.es * kFapuDivisor) * 1e-6f;

  for (const FaceMesh& mesh : model.meshes) {
    State::Mesh out;
    auto [low, high] = State::bounds(mesh.positions);
    M4F_TRY_ASSIGN(int positions, state->view(mesh.positions, kArrayBuffer));
    out.attributes["POSITION"] = state->accessor({{"bufferView", positions}, {"componentType", kFloat},
                                                  {"count", mesh.positions.size()}, {"type", "VEC3"},
                                                  {"min", low}, {"max", high}});
    M4F_TRY_ASSIGN(int normals, state->view(mesh.normals, kArrayBuffer));
    out.attributes["NORMAL"] = state->accessor({{"bufferView", normals}, {"componentType", kFloat},
                                                {"count", mesh.normals.size()}, {"type", "VEC3"}});
    if (!mesh.texcoords.empty()) {
      // glTF puts (0, 0) at the image's top left (§3.7.2.1), VRML at its bottom left.
      std::vector<glm::vec2> flipped;
      for (const glm::vec2& t : mesh.texcoords) flipped.push_back({t.x, 1 - t.y});
      M4F_TRY_ASSIGN(int texcoords, state->view(flipped, kArrayBuffer));
      out.attributes["TEXCOORD_0"] = state->accessor({{"bufferView", texcoords}, {"componentType", kFloat},
                                                      {"count", flipped.size()}, {"type", "VEC2"}});
    }
    if (!mesh.colors.empty()) {
      M4F_TRY_ASSIGN(int colors, state->view(mesh.colors, kArrayBuffer));
      out.attributes["COLOR_0"] = state->accessor({{"bufferView", colors}, {"componentType", kFloat},
                                                   {"count", mesh.colors.size()}, {"type", "VEC3"}});
    }
    M4F_TRY_ASSIGN(int indices, state->view(mesh.triangles, kElementArrayBuffer));
    out.indices = state->accessor({{"bufferView", indices}, {"componentType", kUnsignedInt},
                                   {"count", mesh.triangles.size()}, {"type", "SCALAR"}});
    state->meshes.push_back(std::move(out));
  }
  for (const FaceTexture& texture : model.textures) {
    std::vector<std::uint8_t> png;
    const int ok = stbi_write_png_to_func(
        [](void* context, void* data, int size) {
          auto* bytes = static_cast<std::vector<std::uint8_t>*>(context);
          bytes->insert(bytes->end(), static_cast<std::uint8_t*>(data), static_cast<std::uint8_t*>(data) + size);
        },
        &png, texture.width, texture.height, texture.channels, texture.pixels.data(), texture.width * texture.channels);
    if (ok == 0) return make_error(Errc::Invalid, "the face model's texture cannot be encoded as PNG");
    M4F_TRY_ASSIGN(int image, state->view(png));
    state->images.push_back(image);
  }
  return std::unique_ptr<FaceAnimationWriter>(new FaceAnimationWriter(std::move(state)));
}

systems::Result<void> FaceAnimationWriter::add(double time, const FapValues& values, const DeformedFace& face) {
  State& s = *state_;
  const FaceModel& model = *s.model;
  if (s.times.size() >= kMaxFrames) {
    return make_error(Errc::LimitExceeded, fmt::format("{}: more than {} frames", s.path.string(), kMaxFrames));
  }
  if (face.meshes.size() != model.meshes.size()) return make_error(Errc::Invalid, "the animated face does not fit the model");
  // Keyframe times must increase (glTF §3.11): a repeated time moves on by a microsecond.
  float at = float(time);
  if (!s.times.empty() && !(at > s.times.back())) at = s.times.back() + 1e-6f;
  s.times.push_back(at);
  const glm::mat3 turn = FapInterpretation::head_rotation(values, s.fapu);
  s.turns.push_back(glm::quat_cast(turn));
  const glm::mat3 back = glm::transpose(turn);
  const glm::vec3 pivot = model.rig.head_pivot;

  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    const FaceMesh& neutral = model.meshes[m];
    const DeformedMesh& deformed = face.meshes[m];
    std::vector<std::uint32_t> moved;
    std::vector<glm::vec3> position_deltas, normal_deltas;
    for (std::uint32_t v = 0; v < neutral.positions.size(); ++v) {
      // The motion in the head's own frame: the pivot node turns the head.
      const glm::vec3 dp = pivot + back * (deformed.positions[v] - pivot) - neutral.positions[v];
      const glm::vec3 dn = back * deformed.normals[v] - neutral.normals[v];
      if (glm::length(dp) <= s.position_epsilon && glm::length(dn) <= 1e-4f) continue;
      moved.push_back(v);
      position_deltas.push_back(dp);
      normal_deltas.push_back(dn);
    }
    ordered_json position{{"componentType", kFloat}, {"count", neutral.positions.size()}, {"type", "VEC3"}};
    ordered_json normal = position;
    auto [low, high] = State::bounds(position_deltas);
    // The vertices left out of a sparse target are zeros, and count in its bounds (§5.1.7).
    if (moved.size() < neutral.positions.size()) {
      for (int k = 0; k < 3; ++k) {
        low[std::size_t(k)] = std::min(low[std::size_t(k)].get<float>(), 0.0f);
        high[std::size_t(k)] = std::max(high[std::size_t(k)].get<float>(), 0.0f);
      }
    }
    position["min"] = low;
    position["max"] = high;
    if (!moved.empty()) {
      s.meshes[m].moved = true;
      s.moved_vertices += moved.size();
      M4F_TRY_ASSIGN(int indices, s.view(moved));
      M4F_TRY_ASSIGN(int positions, s.view(position_deltas));
      M4F_TRY_ASSIGN(int normals, s.view(normal_deltas));
      position["sparse"] = {{"count", moved.size()},
                            {"indices", {{"bufferView", indices}, {"componentType", kUnsignedInt}}},
                            {"values", {{"bufferView", positions}}}};
      normal["sparse"] = {{"count", moved.size()},
                          {"indices", {{"bufferView", indices}, {"componentType", kUnsignedInt}}},
                          {"values", {{"bufferView", normals}}}};
    }
    s.meshes[m].targets.push_back({std::move(position), std::move(normal)});
  }
  return {};
}

systems::Result<FaceExportSummary> FaceAnimationWriter::finish() {
  State& s = *state_;
  const FaceModel& model = *s.model;
  const std::size_t frames = s.times.size();
  ordered_json animation_samplers = ordered_json::array(), channels = ordered_json::array();
  if (frames > 0) {
    M4F_TRY_ASSIGN(int times, s.view(s.times));
    const int input = s.accessor({{"bufferView", times}, {"componentType", kFloat}, {"count", frames}, {"type", "SCALAR"},
                                  {"min", {s.times.front()}}, {"max", {s.times.back()}}});
    std::vector<float> quaternions;
    for (const glm::quat& q : s.turns) quaternions.insert(quaternions.end(), {q.x, q.y, q.z, q.w});
    M4F_TRY_ASSIGN(int turns, s.view(quaternions));
    const int rotation = s.accessor({{"bufferView", turns}, {"componentType", kFloat}, {"count", frames}, {"type", "VEC4"}});
    animation_samplers.push_back({{"input", input}, {"interpolation", "LINEAR"}, {"output", rotation}});
    channels.push_back({{"sampler", 0}, {"target", {{"node", 0}, {"path", "rotation"}}}});
    // Keyframe k weighs target k alone: frames × frames weights, of which the diagonal is 1.
    std::vector<std::uint32_t> diagonal(frames);
    for (std::size_t k = 0; k < frames; ++k) diagonal[k] = std::uint32_t(k * frames + k);
    const std::vector<float> ones(frames, 1.0f);
    M4F_TRY_ASSIGN(int diagonal_view, s.view(diagonal));
    M4F_TRY_ASSIGN(int ones_view, s.view(ones));
    for (std::size_t m = 0; m < model.meshes.size(); ++m) {
      if (!s.meshes[m].moved) continue;
      const int weights = s.accessor({{"componentType", kFloat},
                                      {"count", frames * frames},
                                      {"type", "SCALAR"},
                                      {"sparse",
                                       {{"count", frames},
                                        {"indices", {{"bufferView", diagonal_view}, {"componentType", kUnsignedInt}}},
                                        {"values", {{"bufferView", ones_view}}}}}});
      channels.push_back({{"sampler", animation_samplers.size()}, {"target", {{"node", 2 + m}, {"path", "weights"}}}});
      animation_samplers.push_back({{"input", input}, {"interpolation", "LINEAR"}, {"output", weights}});
    }
  }

  const glm::vec3 pivot = model.rig.head_pivot;
  ordered_json nodes = ordered_json::array();
  ordered_json mesh_nodes = ordered_json::array();
  for (std::size_t m = 0; m < model.meshes.size(); ++m) mesh_nodes.push_back(2 + m);
  nodes.push_back({{"name", "head_pivot"}, {"translation", {pivot.x, pivot.y, pivot.z}}, {"children", {1}}});
  nodes.push_back({{"name", "head"}, {"translation", {-pivot.x, -pivot.y, -pivot.z}}, {"children", mesh_nodes}});
  ordered_json meshes = ordered_json::array(), materials = ordered_json::array();
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    const FaceMesh& mesh = model.meshes[m];
    nodes.push_back({{"name", mesh.name}, {"mesh", m}});
    ordered_json primitive{{"attributes", s.meshes[m].attributes}, {"indices", s.meshes[m].indices}, {"material", m}};
    ordered_json described{{"name", mesh.name}};
    if (s.meshes[m].moved) {
      ordered_json targets = ordered_json::array();
      for (auto& [position, normal] : s.meshes[m].targets) {
        targets.push_back({{"POSITION", s.accessor(std::move(position))}, {"NORMAL", s.accessor(std::move(normal))}});
      }
      primitive["targets"] = std::move(targets);
      described["weights"] = std::vector<float>(frames, 0.0f);
    }
    described["primitives"] = ordered_json::array({primitive});
    meshes.push_back(std::move(described));
    const FaceMaterial& material = mesh.material;
    ordered_json pbr{{"baseColorFactor", {material.diffuse.r, material.diffuse.g, material.diffuse.b, 1 - material.transparency}},
                     {"metallicFactor", 0.0},
                     {"roughnessFactor", std::clamp(1.0f - material.shininess, 0.2f, 1.0f)}};
    if (material.texture && *material.texture < s.images.size()) pbr["baseColorTexture"] = {{"index", *material.texture}};
    ordered_json described_material{{"name", mesh.name}, {"pbrMetallicRoughness", pbr}};
    if (material.transparency > 0) described_material["alphaMode"] = "BLEND";
    materials.push_back(std::move(described_material));
  }
  ordered_json gltf{{"asset", {{"version", "2.0"}, {"generator", "m4face face export"}}},
                    {"scene", 0},
                    {"scenes", {{{"name", model.name}, {"nodes", {0}}}}},
                    {"nodes", nodes},
                    {"meshes", meshes},
                    {"materials", materials}};
  if (!s.images.empty()) {
    ordered_json images = ordered_json::array(), textures = ordered_json::array();
    for (std::size_t t = 0; t < s.images.size(); ++t) {
      images.push_back({{"bufferView", s.images[t]}, {"mimeType", "image/png"}});
      textures.push_back({{"sampler", 0}, {"source", t}});
    }
    gltf["images"] = images;
    gltf["textures"] = textures;
    gltf["samplers"] = {{{"magFilter", 9729}, {"minFilter", 9987}}};
  }
  if (frames > 0) gltf["animations"] = {{{"name", "faps"}, {"samplers", animation_samplers}, {"channels", channels}}};
  gltf["accessors"] = s.accessors;
  gltf["bufferViews"] = s.views;
  gltf["buffers"] = {{{"byteLength", s.length}}};

  std::string json = gltf.dump();
  json.append((4 - json.size() % 4) % 4, ' ');
  if (std::fclose(s.binary) != 0) {
    s.binary = nullptr;
    return s.io_error(s.temporary, "cannot write");
  }
  s.binary = nullptr;
  std::FILE* in = std::fopen(s.temporary.c_str(), "rb");
  if (in == nullptr) return s.io_error(s.temporary, "cannot read");
  std::FILE* out = std::fopen(s.path.c_str(), "wb");
  if (out == nullptr) {
    std::fclose(in);
    return s.io_error(s.path, "cannot create");
  }
  const std::uint64_t total = 12 + 8 + json.size() + 8 + s.length;
  auto fail = [&](const std::filesystem::path& file, const char* what) {
    auto error = s.io_error(file, what);
    std::fclose(in);
    std::fclose(out);
    std::error_code ignored;
    std::filesystem::remove(s.temporary, ignored);
    return error;
  };
  if (total > std::numeric_limits<std::uint32_t>::max()) {
    std::fclose(in);
    std::fclose(out);
    return make_error(Errc::LimitExceeded, fmt::format("{}: a GLB file holds at most 4 GiB", s.path.string()));
  }
  const std::uint32_t header[5] = {kGlbMagic, 2, std::uint32_t(total), std::uint32_t(json.size()), kJsonChunk};
  const std::uint32_t bin_header[2] = {std::uint32_t(s.length), kBinChunk};
  if (std::fwrite(header, sizeof header, 1, out) != 1 || std::fwrite(json.data(), 1, json.size(), out) != json.size() ||
      std::fwrite(bin_header, sizeof bin_header, 1, out) != 1) {
    return fail(s.path, "cannot write");
  }
  std::vector<char> chunk(1 << 20);
  for (;;) {
    const std::size_t got = std::fread(chunk.data(), 1, chunk.size(), in);
    if (got > 0 && std::fwrite(chunk.data(), 1, got, out) != got) return fail(s.path, "cannot write");
    if (got < chunk.size()) {
      if (std::ferror(in)) return fail(s.temporary, "cannot read");
      break;
    }
  }
  std::fclose(in);
  if (std::fclose(out) != 0) {
    std::error_code ignored;
    std::filesystem::remove(s.temporary, ignored);
    return s.io_error(s.path, "cannot write");
  }
  std::error_code ignored;
  std::filesystem::remove(s.temporary, ignored);
  return FaceExportSummary{frames, total, s.moved_vertices};
}

systems::Result<FaceExportSummary> export_face_animation(const FaceModel& model, FapSource& source,
                                                         const std::filesystem::path& path) {
  M4F_TRY_ASSIGN(FaceAnimator animator, FaceAnimator::create(model));
  M4F_TRY_ASSIGN(auto writer, FaceAnimationWriter::create(model, animator.interpretation().fapu(), path));
  TimedFapFrame frame;
  for (;;) {
    M4F_TRY_ASSIGN(const bool more, source.next(frame));
    if (!more) break;
    const FapValues values = animator.resolve(frame.faps);
    M4F_TRY(writer->add(frame.time, values, animator.animate(values)));
  }
  return writer->finish();
}

}  // namespace m4f::visual::face
