#include "visual/face/rendered_face.hpp"

#include <string_view>
#include <utility>

#include <fmt/format.h>

namespace m4f::visual::face {

namespace {

using bifs::FieldValue;
using bifs::NodePtr;
using systems::Errc;
using systems::make_error;

bifs::Vec3f vec(glm::vec3 v) { return {v.x, v.y, v.z}; }

std::vector<bifs::Vec3f> vectors(const std::vector<glm::vec3>& from) {
  std::vector<bifs::Vec3f> to;
  to.reserve(from.size());
  for (const glm::vec3& v : from) to.push_back(vec(v));
  return to;
}

class NodeBuilder {
 public:
  explicit NodeBuilder(bifs::SceneGraph& graph) : graph_(graph) {}
  systems::Result<NodePtr> make(std::string_view type, std::vector<std::pair<std::string_view, FieldValue>> fields) {
    auto node = graph_.create_node(type);
    if (!node) return std::move(node).error();
    for (auto& [name, value] : fields) {
      const auto index = (*node)->field_index(name);
      if (!index) return make_error(Errc::Invalid, fmt::format("{} has no field {}", type, name));
      auto stored = (*node)->set(*index, std::move(value));
      if (!stored) return std::move(stored).error();
    }
    return *node;
  }

 private:
  bifs::SceneGraph& graph_;
};

// SFImage rows run bottom to top (VRML97 §5.5); the model's texture rows run top first.
bifs::Image pixel_image(const FaceTexture& texture) {
  bifs::Image image;
  image.width = std::uint16_t(texture.width);
  image.height = std::uint16_t(texture.height);
  image.components = std::uint8_t(texture.channels);
  const std::size_t row = std::size_t(texture.width) * std::size_t(texture.channels);
  image.pixels.resize(row * std::size_t(texture.height));
  for (int y = 0; y < texture.height; ++y) {
    std::copy_n(texture.pixels.begin() + std::ptrdiff_t(row * std::size_t(texture.height - 1 - y)), row,
                image.pixels.begin() + std::ptrdiff_t(row * std::size_t(y)));
  }
  return image;
}

}  // namespace

systems::Result<RenderedFace> RenderedFace::create(bifs::SceneGraph& graph, const FaceModel& model) {
  NodeBuilder b(graph);
  RenderedFace rendered;
  std::vector<NodePtr> shapes;
  std::vector<NodePtr> textures(model.textures.size());
  for (const FaceMesh& mesh : model.meshes) {
    const FaceMaterial& m = mesh.material;
    auto material = b.make("Material", {{"diffuseColor", bifs::Color{m.diffuse.r, m.diffuse.g, m.diffuse.b}},
                                        {"specularColor", bifs::Color{m.specular.r, m.specular.g, m.specular.b}},
                                        {"shininess", m.shininess},
                                        {"transparency", m.transparency}});
    if (!material) return std::move(material).error();
    std::vector<std::pair<std::string_view, FieldValue>> appearance_fields{{"material", *material}};
    if (m.texture && *m.texture < model.textures.size()) {
      NodePtr& texture = textures[*m.texture];
      if (!texture) {
        auto made = b.make("PixelTexture", {{"image", pixel_image(model.textures[*m.texture])}});
        if (!made) return std::move(made).error();
        texture = *made;
      }
      appearance_fields.push_back({"texture", texture});
    }
    auto appearance = b.make("Appearance", std::move(appearance_fields));
    if (!appearance) return std::move(appearance).error();

    auto coordinate = b.make("Coordinate", {{"point", vectors(mesh.positions)}});
    if (!coordinate) return std::move(coordinate).error();
    auto normal = b.make("Normal", {{"vector", vectors(mesh.normals)}});
    if (!normal) return std::move(normal).error();
    std::vector<std::int32_t> index;
    index.reserve(mesh.triangles.size() / 3 * 4);
    for (std::size_t t = 0; t + 2 < mesh.triangles.size(); t += 3) {
      index.insert(index.end(), {std::int32_t(mesh.triangles[t]), std::int32_t(mesh.triangles[t + 1]),
                                 std::int32_t(mesh.triangles[t + 2]), -1});
    }
    std::vector<std::pair<std::string_view, FieldValue>> geometry_fields{
        {"coord", *coordinate}, {"normal", *normal}, {"coordIndex", std::move(index)}, {"solid", true}};
    if (!mesh.texcoords.empty()) {
      std::vector<bifs::Vec2f> points;
      for (const glm::vec2& t : mesh.texcoords) points.push_back({t.x, t.y});
      auto texcoord = b.make("TextureCoordinate", {{"point", std::move(points)}});
      if (!texcoord) return std::move(texcoord).error();
      geometry_fields.push_back({"texCoord", *texcoord});
    }
    if (!mesh.colors.empty()) {
      std::vector<bifs::Color> colors;
      for (const glm::vec3& c : mesh.colors) colors.push_back({c.r, c.g, c.b});
      auto color = b.make("Color", {{"color", std::move(colors)}});
      if (!color) return std::move(color).error();
      geometry_fields.push_back({"color", *color});
    }
    auto geometry = b.make("IndexedFaceSet", std::move(geometry_fields));
    if (!geometry) return std::move(geometry).error();
    auto shape = b.make("Shape", {{"appearance", *appearance}, {"geometry", *geometry}});
    if (!shape) return std::move(shape).error();
    shapes.push_back(*shape);
    rendered.meshes_.push_back({*coordinate, *normal});
  }
  auto root = b.make("Transform", {{"children", std::move(shapes)}});
  if (!root) return std::move(root).error();
  rendered.root_ = *root;
  if (!rendered.meshes_.empty()) {
    rendered.point_field_ = *rendered.meshes_.front().coordinate->field_index("point");
    rendered.vector_field_ = *rendered.meshes_.front().normal->field_index("vector");
  }
  return rendered;
}

systems::Result<void> RenderedFace::write(bifs::SceneGraph& graph, bifs::Node& face_node, const DeformedFace& face) {
  if (face.meshes.size() != meshes_.size()) {
    return make_error(Errc::Invalid, "the animated face has another number of meshes than its rendered nodes");
  }
  for (std::size_t m = 0; m < meshes_.size(); ++m) {
    auto points = graph.set_field(*meshes_[m].coordinate, point_field_, vectors(face.meshes[m].positions));
    if (!points) return points;
    auto normals = graph.set_field(*meshes_[m].normal, vector_field_, vectors(face.meshes[m].normals));
    if (!normals) return normals;
  }
  const auto field = face_node.field_index("renderedFace");
  if (!field) return make_error(Errc::Invalid, fmt::format("{} has no renderedFace field", face_node.type_name()));
  const auto* current = std::get_if<std::vector<NodePtr>>(&face_node.value(*field));
  if (current != nullptr && current->size() == 1 && current->front() == root_) return {};
  return graph.set_field(face_node, *field, std::vector<NodePtr>{root_});
}

}  // namespace m4f::visual::face
