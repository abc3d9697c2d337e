#include "compositor/render/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>
#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "compositor/render/gpu_mesh.hpp"
#include "compositor/render/node_kind.hpp"
#include "compositor/render/scene_shaders.hpp"

namespace m4f::compositor {
namespace {

using bifs::Node;
using bifs::NodePtr;

// The node types the renderer treats specially, looked up once by name in the node tables.
enum class Kind : std::uint8_t {
  Other,
  Anchor,
  AudioBuffer,
  AudioClip,
  AudioSource,
  Background,
  Background2D,
  Billboard,
  Bitmap,
  Collision,
  DirectionalLight,
  Face,
  Fog,
  Form,
  Group,
  ImageTexture,
  IndexedLineSet,
  IndexedLineSet2D,
  Inline,
  LOD,
  Layer2D,
  Layer3D,
  Layout,
  Material,
  Material2D,
  MovieTexture,
  NavigationInfo,
  OrderedGroup,
  PathLayout,
  PixelTexture,
  PointLight,
  PointSet,
  PointSet2D,
  Script,
  Shape,
  Sound,
  Sound2D,
  SpotLight,
  Switch,
  Text,
  Transform,
  Transform2D,
  TransformMatrix2D,
  Viewpoint,
  WideSound,
  XLineProperties,
};

Kind kind_of(const Node& node) {
  static constexpr std::pair<std::string_view, Kind> kNamed[] = {
      {"Anchor", Kind::Anchor},
      {"AudioBuffer", Kind::AudioBuffer},
      {"AudioClip", Kind::AudioClip},
      {"AudioSource", Kind::AudioSource},
      {"Background", Kind::Background},
      {"Background2D", Kind::Background2D},
      {"Billboard", Kind::Billboard},
      {"Bitmap", Kind::Bitmap},
      {"Collision", Kind::Collision},
      {"DirectionalLight", Kind::DirectionalLight},
      {"Face", Kind::Face},
      {"Fog", Kind::Fog},
      {"Form", Kind::Form},
      {"Group", Kind::Group},
      {"ImageTexture", Kind::ImageTexture},
      {"IndexedLineSet", Kind::IndexedLineSet},
      {"IndexedLineSet2D", Kind::IndexedLineSet2D},
      {"Inline", Kind::Inline},
      {"LOD", Kind::LOD},
      {"Layer2D", Kind::Layer2D},
      {"Layer3D", Kind::Layer3D},
      {"Layout", Kind::Layout},
      {"Material", Kind::Material},
      {"Material2D", Kind::Material2D},
      {"MovieTexture", Kind::MovieTexture},
      {"NavigationInfo", Kind::NavigationInfo},
      {"OrderedGroup", Kind::OrderedGroup},
      {"PathLayout", Kind::PathLayout},
      {"PixelTexture", Kind::PixelTexture},
      {"PointLight", Kind::PointLight},
      {"PointSet", Kind::PointSet},
      {"PointSet2D", Kind::PointSet2D},
      {"Script", Kind::Script},
      {"Shape", Kind::Shape},
      {"Sound", Kind::Sound},
      {"Sound2D", Kind::Sound2D},
      {"SpotLight", Kind::SpotLight},
      {"Switch", Kind::Switch},
      {"Text", Kind::Text},
      {"Transform", Kind::Transform},
      {"Transform2D", Kind::Transform2D},
      {"TransformMatrix2D", Kind::TransformMatrix2D},
      {"Viewpoint", Kind::Viewpoint},
      {"WideSound", Kind::WideSound},
      {"XLineProperties", Kind::XLineProperties},
  };
  static const std::vector<Kind> kinds = detail::kinds_by_tag<Kind>(kNamed, Kind::Other);
  return node.is_proto_instance() ? Kind::Other : kinds[node.tag()];
}

bool is(const Node& node, Kind kind) { return kind_of(node) == kind; }

glm::vec3 to_glm(const bifs::Vec3f& v) { return {v.x, v.y, v.z}; }
glm::vec3 to_glm(const bifs::Color& c) { return {c.r, c.g, c.b}; }
glm::vec2 to_glm(const bifs::Vec2f& v) { return {v.x, v.y}; }

template <class T>
T field_or(const Node& node, std::string_view name, T fallback) {
  const T* value = node.get_if<T>(name);
  return value != nullptr ? *value : fallback;
}

NodePtr node_field(const Node& node, std::string_view name) {
  const NodePtr* value = node.get_if<NodePtr>(name);
  return value != nullptr ? *value : nullptr;
}

const std::vector<NodePtr>& node_list(const Node& node, std::string_view name) {
  static const std::vector<NodePtr> kNone;
  const auto* value = node.get_if<std::vector<NodePtr>>(name);
  return value != nullptr ? *value : kNone;
}

glm::mat4 rotation_matrix(const bifs::Rotation& rotation) {
  const glm::vec3 axis(rotation.x, rotation.y, rotation.z);
  const float length = glm::length(axis);
  if (length < 1e-12f || !std::isfinite(length) || !std::isfinite(rotation.angle)) return glm::mat4(1.0f);
  return glm::rotate(glm::mat4(1.0f), rotation.angle, axis / length);
}

// VRML97 §6.52: T × C × R × SR × S × -SR × -C.
glm::mat4 transform_matrix(const Node& node) {
  const glm::vec3 center = to_glm(field_or(node, "center", bifs::Vec3f{}));
  const glm::mat4 scale_orientation = rotation_matrix(field_or(node, "scaleOrientation", bifs::Rotation{}));
  glm::mat4 m = glm::translate(glm::mat4(1.0f), to_glm(field_or(node, "translation", bifs::Vec3f{})));
  m = glm::translate(m, center);
  m *= rotation_matrix(field_or(node, "rotation", bifs::Rotation{}));
  m *= scale_orientation;
  m = glm::scale(m, to_glm(field_or(node, "scale", bifs::Vec3f{1, 1, 1})));
  m *= glm::transpose(scale_orientation);
  return glm::translate(m, -center);
}

glm::mat4 rotation_z(float angle) { return glm::rotate(glm::mat4(1.0f), angle, glm::vec3(0, 0, 1)); }

// 14496-1 Transform2D, the 2-D form of VRML's Transform: T × C × R × SR × S × -SR × -C.
glm::mat4 transform2d_matrix(const Node& node) {
  const glm::vec2 center = to_glm(field_or(node, "center", bifs::Vec2f{}));
  const glm::vec2 translation = to_glm(field_or(node, "translation", bifs::Vec2f{}));
  const glm::vec2 scale = to_glm(field_or(node, "scale", bifs::Vec2f{1, 1}));
  const float scale_orientation = field_or(node, "scaleOrientation", 0.0f);
  glm::mat4 m = glm::translate(glm::mat4(1.0f), glm::vec3(translation + center, 0));
  m *= rotation_z(field_or(node, "rotationAngle", 0.0f));
  m *= rotation_z(scale_orientation);
  m = glm::scale(m, glm::vec3(scale, 1));
  m *= rotation_z(-scale_orientation);
  return glm::translate(m, glm::vec3(-center, 0));
}

// 14496-1 TransformMatrix2D: [mxx mxy tx; myx myy ty].
glm::mat4 transform_matrix2d_matrix(const Node& node) {
  glm::mat4 m(1.0f);
  m[0][0] = field_or(node, "mxx", 1.0f);
  m[1][0] = field_or(node, "mxy", 0.0f);
  m[3][0] = field_or(node, "tx", 0.0f);
  m[0][1] = field_or(node, "myx", 0.0f);
  m[1][1] = field_or(node, "myy", 1.0f);
  m[3][1] = field_or(node, "ty", 0.0f);
  return m;
}

// VRML97 §6.50 TextureTransform: Tc' = -C × S × R × C × T × Tc.
glm::mat3 texture_matrix(const Node* node) {
  if (node == nullptr) return glm::mat3(1.0f);
  const glm::vec2 center = to_glm(field_or(*node, "center", bifs::Vec2f{}));
  const glm::vec2 scale = to_glm(field_or(*node, "scale", bifs::Vec2f{1, 1}));
  const glm::vec2 translation = to_glm(field_or(*node, "translation", bifs::Vec2f{}));
  const float angle = field_or(*node, "rotation", 0.0f);
  const auto translate = [](glm::vec2 t) {
    glm::mat3 m(1.0f);
    m[2] = glm::vec3(t, 1);
    return m;
  };
  glm::mat3 rotate(1.0f);
  rotate[0] = glm::vec3(std::cos(angle), std::sin(angle), 0);
  rotate[1] = glm::vec3(-std::sin(angle), std::cos(angle), 0);
  glm::mat3 scaling(1.0f);
  scaling[0][0] = scale.x;
  scaling[1][1] = scale.y;
  return translate(-center) * scaling * rotate * translate(center) * translate(translation);
}

enum class LightType : int { Directional = 0, Point = 1, Spot = 2 };

struct Light {
  LightType type = LightType::Directional;
  glm::vec3 color{1.0f};
  float intensity = 1;
  float ambient = 0;
  glm::vec3 position{0.0f};   // layer space
  glm::vec3 direction{0, 0, -1};
  glm::vec3 attenuation{1, 0, 0};
  float radius = 100;
  float beam_width = 1.570796f;
  float cut_off = 0.785398f;
};
using LightList = std::shared_ptr<const std::vector<Light>>;

Light light_of(const Node& node, const glm::mat4& model) {
  Light light;
  light.color = to_glm(field_or(node, "color", bifs::Color{1, 1, 1}));
  light.intensity = std::clamp(field_or(node, "intensity", 1.0f), 0.0f, 1.0f);
  light.ambient = std::clamp(field_or(node, "ambientIntensity", 0.0f), 0.0f, 1.0f);
  if (is(node, Kind::DirectionalLight)) {
    light.type = LightType::Directional;
  } else {
    light.type = is(node, Kind::SpotLight) ? LightType::Spot : LightType::Point;
    light.position = glm::vec3(model * glm::vec4(to_glm(field_or(node, "location", bifs::Vec3f{})), 1));
    light.attenuation = to_glm(field_or(node, "attenuation", bifs::Vec3f{1, 0, 0}));
    light.radius = field_or(node, "radius", 100.0f);
    light.beam_width = field_or(node, "beamWidth", 1.570796f);
    light.cut_off = field_or(node, "cutOffAngle", 0.785398f);
  }
  const glm::vec3 direction = glm::mat3(model) * to_glm(field_or(node, "direction", bifs::Vec3f{0, 0, -1}));
  light.direction = glm::length(direction) > 1e-12f ? glm::normalize(direction) : glm::vec3(0, 0, -1);
  return light;
}

bool light_on(const Node& node) { return field_or(node, "on", true); }

// The node an instance draws as: the first node of its expanded body (VRML97 §4.8.3).
NodePtr drawn_ptr(const NodePtr& node) {
  if (!node || !node->is_proto_instance()) return node;
  const auto& body = node->instance_body();
  return body.empty() ? nullptr : drawn_ptr(body.front());
}

const Node* drawn_node(const NodePtr& node) { return drawn_ptr(node).get(); }

// What a Shape's appearance says, resolved for drawing.
struct Surface {
  bool lit = false;
  glm::vec3 diffuse{0.8f};
  glm::vec3 emissive{0.0f};
  glm::vec3 specular{0.0f};
  float ambient_intensity = 0.2f;
  float shininess = 0.2f;
  float alpha = 1;
  glm::vec3 unlit_color{1.0f};
  bool fill = true;
  bool outline = false;
  glm::vec3 line_color{0.0f};
  float line_width = -1;  // in layer units; negative: one pixel (no LineProperties)
  const GpuTexture* texture = nullptr;
  glm::mat3 texture_matrix{1.0f};
};

struct Rect {
  float x = 0, y = 0, width = 0, height = 0;  // frame pixels, y up from the bottom
};

struct DrawItem;
struct LayerPlan;

struct DrawItem {
  const GpuMesh* mesh = nullptr;
  glm::mat4 model{1.0f};
  Surface surface;
  LightList lights;  // scoped DirectionalLights
  glm::vec3 center{0.0f};  // layer space, for sorting transparent shapes
  bool transparent = false;
  std::unique_ptr<LayerPlan> layer;  // a nested Layer2D/Layer3D drawn at this place instead
};

// The bindable nodes of one layer: the first of each kind found (VRML97 §4.6.10 initial binding).
struct Bindables {
  NodePtr viewpoint;
  glm::mat4 viewpoint_model{1.0f};
  NodePtr navigation;
  NodePtr background;  // Background or Background2D
  NodePtr fog;
  std::vector<Light> global_lights;  // PointLight and SpotLight light the whole layer
};

struct LayerPlan {
  bool three_d = false;
  Rect viewport;
  glm::vec2 size{0.0f};  // in layer units
  float unit_scale = 1;   // frame pixels per layer unit
  float scene_pixels_per_unit = 1;  // 1 with pixel metrics, else half the scene's smaller side
  glm::mat4 projection{1.0f};
  glm::mat4 view{1.0f};
  glm::vec3 camera{0.0f};  // layer space
  glm::vec3 camera_up{0, 1, 0};
  bool headlight = false;
  glm::vec3 headlight_direction{0, 0, -1};  // layer space: the camera's view direction
  Bindables bindables;
  const GpuTexture* background_texture = nullptr;
  std::vector<DrawItem> items;
  bool pixel_metric = false;
  std::uint8_t fog_type = 0;  // ShapeVariant::fog
  glm::vec3 fog_color{1.0f};
  float fog_range = 0;
};

// A cached GL object and what it was made from: a change to any source rebuilds it.
template <class Object>
struct CacheEntry {
  std::weak_ptr<Node> node;
  std::vector<const Node*> sources;
  std::unique_ptr<Object> object;
  std::uint64_t last_frame = 0;
};

// A mesh once changed is likely animated: its build is kept, so that a change to its Coordinate
// or Normal alone rewrites its vertices (refresh_vertices) instead of tessellating it again.
struct MeshEntry : CacheEntry<GpuMesh> {
  std::unique_ptr<GeometryResult> kept;
  bool stale = false;        // a source changed since the last frame
  bool refreshable = false;  // … and every changed source is what `kept` refreshes from
};

}  // namespace

struct Renderer::Impl {
  OffscreenContext& context;
  const GlApi& gl;
  RenderOptions options;
  std::unordered_map<std::uint32_t, ShapeProgram> shape_programs;  // by ShapeVariant::key
  BackgroundProgram background_program;
  GLuint empty_vertex_array = 0;
  float max_line_width = 1;
  RenderStats stats;
  std::uint64_t frame = 0;

  std::unordered_map<const Node*, MeshEntry> meshes;
  std::unordered_map<const Node*, CacheEntry<GpuTexture>> textures;
  std::unique_ptr<GpuMesh> unit_square;  // Background2D images and Bitmaps
  // Nodes changed since the last frame, filled by the graph observers.
  std::shared_ptr<std::unordered_set<const Node*>> changed = std::make_shared<std::unordered_set<const Node*>>();
  struct Subscription {
    std::weak_ptr<const void> alive;  // expires with the observer, that is with the graph
  };
  std::unordered_map<const bifs::SceneGraph*, Subscription> subscriptions;

  std::set<std::string> warned;
  std::vector<std::string> warnings;

  // Per frame.
  const SceneServices* services = nullptr;
  std::uint32_t max_depth = 0;
  std::uint32_t inline_depth = 0;

  Impl(OffscreenContext& ctx, RenderOptions opts) : context(ctx), gl(*ctx.gl()), options(opts) {}

  ~Impl() {
    static_cast<void>(context.make_current());  // the GL objects below belong to this context
    meshes.clear();
    textures.clear();
    unit_square.reset();
    gl.DeleteVertexArrays(1, &empty_vertex_array);
    for (const auto& [key, program] : shape_programs) gl.DeleteProgram(program.name);
    gl.DeleteProgram(background_program.name);
  }

  void warn(const std::string& message) {
    if (warned.insert(message).second) warnings.push_back(message);
  }

  void subscribe(bifs::SceneGraph& graph) {
    auto found = subscriptions.find(&graph);
    if (found != subscriptions.end() && !found->second.alive.expired()) return;
    // The token lives in the observer, so it expires when the graph (and its observers) go; the
    // renderer then never touches that graph again, and a new graph at the same address subscribes anew.
    auto token = std::make_shared<int>(0);
    std::weak_ptr<std::unordered_set<const Node*>> sink = changed;
    graph.observe([sink, token](Node& node, std::size_t) {
      if (auto set = sink.lock()) set->insert(&node);
    });
    subscriptions[&graph] = {std::weak_ptr<const void>(token)};
  }

  template <class Object>
  void drop_changed(std::unordered_map<const Node*, CacheEntry<Object>>& cache) {
    for (auto it = cache.begin(); it != cache.end();) {
      const auto& entry = it->second;
      const bool stale = entry.node.expired() || std::any_of(entry.sources.begin(), entry.sources.end(), [&](const Node* n) {
                           return changed->contains(n);
                         });
      it = stale ? cache.erase(it) : std::next(it);
    }
  }

  // Meshes are kept when a source changed, to be refreshed or rebuilt if they are drawn.
  void mark_changed_meshes() {
    for (auto it = meshes.begin(); it != meshes.end();) {
      MeshEntry& entry = it->second;
      if (entry.node.expired()) {
        it = meshes.erase(it);
        continue;
      }
      const VertexRefresh* refresh = entry.kept && entry.kept->refresh ? &*entry.kept->refresh : nullptr;
      bool follows = refresh != nullptr;
      for (const Node* source : entry.sources) {
        if (!changed->contains(source)) continue;
        entry.stale = true;
        follows = follows && (source == refresh->coord || source == refresh->normal);
      }
      entry.refreshable = entry.stale && follows;
      ++it;
    }
  }

  template <class Cache>
  void drop_unused(Cache& cache) {
    std::erase_if(cache, [&](const auto& item) { return item.second.last_frame != frame; });
  }

  // ---- Resources ----

  const GpuMesh* mesh_for(const NodePtr& geometry) {
    auto found = meshes.find(geometry.get());
    const bool known = found != meshes.end() && found->second.node.lock() == geometry;
    if (known) {
      MeshEntry& entry = found->second;
      entry.last_frame = frame;
      if (!entry.stale) return entry.object.get();
      if (entry.refreshable && refresh_vertices(*entry.kept) && entry.object->update_vertices(entry.kept->mesh)) {
        entry.stale = false;
        ++stats.meshes_refreshed;
        return entry.object.get();
      }
    }
    auto built = build_geometry(*geometry, options.geometry);
    if (!built) {
      if (known) meshes.erase(found);
      warn(fmt::format("{} is not drawn: {}", geometry->type_name(), built.error().describe()));
      return nullptr;
    }
    for (const auto& warning : built->warnings) warn(fmt::format("{}: {}", geometry->type_name(), warning));
    MeshEntry entry;
    entry.node = geometry;
    entry.sources = built->sources;
    entry.object = std::make_unique<GpuMesh>(gl, built->mesh);
    entry.last_frame = frame;
    if (known && built->refresh) entry.kept = std::make_unique<GeometryResult>(std::move(*built));
    ++stats.meshes_built;
    return (meshes[geometry.get()] = std::move(entry)).object.get();
  }

  const GpuTexture* texture_for(const NodePtr& texture, std::span<const bifs::Url> urls) {
    auto found = textures.find(texture.get());
    if (found != textures.end() && found->second.node.lock() == texture) {
      found->second.last_frame = frame;
      return found->second.object.get();
    }
    systems::Result<RgbaImage> image = systems::make_error(systems::Errc::Unsupported, "no image");
    if (is(*texture, Kind::PixelTexture)) {
      image = image_from_sfimage(field_or(*texture, "image", bifs::Image{}));
    } else if (services->images == nullptr) {
      image = systems::make_error(systems::Errc::Unsupported, "no image loader");
    } else {
      static const systems::demux::OdTable kNoObjects;
      auto loaded = services->images->load(urls, services->objects != nullptr ? *services->objects : kNoObjects);
      if (loaded) image = **loaded;
      else image = std::move(loaded).error();
    }
    CacheEntry<GpuTexture> entry;
    entry.node = texture;
    entry.sources = {texture.get()};
    entry.last_frame = frame;
    if (!image) {
      warn(fmt::format("{} is not drawn: {}", texture->type_name(), image.error().describe()));
    } else if (image->width == 0 || image->height == 0) {
      // An empty PixelTexture: VRML97 §6.33 draws the shape untextured.
    } else {
      const TextureSampling sampling{field_or(*texture, "repeatS", true), field_or(*texture, "repeatT", true)};
      entry.object = std::make_unique<GpuTexture>(gl, *image, sampling);
      ++stats.textures_loaded;
    }
    return (textures[texture.get()] = std::move(entry)).object.get();
  }

  const GpuMesh& square() {
    if (!unit_square) {
      Mesh mesh;
      mesh.positions = {{-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}, {0.5f, 0.5f, 0}, {-0.5f, 0.5f, 0}};
      mesh.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      mesh.indices = {0, 1, 2, 0, 2, 3};
      mesh.solid = false;
      unit_square = std::make_unique<GpuMesh>(gl, mesh);
    }
    return *unit_square;
  }

  // ---- Traversal ----

  struct State {
    glm::mat4 model{1.0f};
    LightList lights;
    std::uint32_t depth = 0;
  };

  // The first bindables and every Point/SpotLight of a layer, not entering nested layers.
  void find_bindables(const NodePtr& node_ptr, const glm::mat4& model, Bindables& found, std::uint32_t depth) {
    const NodePtr node = drawn_ptr(node_ptr);
    if (!node || depth > max_depth || node->is_proto_instance()) return;
    switch (kind_of(*node)) {
      case Kind::Viewpoint:
        if (!found.viewpoint) {
          found.viewpoint = node;
          found.viewpoint_model = model;
        }
        return;
      case Kind::NavigationInfo:
        if (!found.navigation) found.navigation = node;
        return;
      case Kind::Background:
      case Kind::Background2D:
        if (!found.background) found.background = node;
        return;
      case Kind::Fog:
        if (!found.fog) found.fog = node;
        return;
      case Kind::PointLight:
      case Kind::SpotLight:
        if (light_on(*node)) found.global_lights.push_back(light_of(*node, model));
        return;
      case Kind::Layer2D:
      case Kind::Layer3D:
      case Kind::Shape:
        return;
      case Kind::Transform: {
        const glm::mat4 inner = model * transform_matrix(*node);
        for (const auto& child : node_list(*node, "children")) find_bindables(child, inner, found, depth + 1);
        return;
      }
      case Kind::Transform2D: {
        const glm::mat4 inner = model * transform2d_matrix(*node);
        for (const auto& child : node_list(*node, "children")) find_bindables(child, inner, found, depth + 1);
        return;
      }
      case Kind::Switch: {
        const auto& choice = node_list(*node, "choice");
        const std::int32_t which = field_or(*node, "whichChoice", std::int32_t{-1});
        if (which >= 0 && std::size_t(which) < choice.size()) find_bindables(choice[std::size_t(which)], model, found, depth + 1);
        return;
      }
      default:
        break;
    }
    bifs::for_each_child(*node, [&](const NodePtr& child) { find_bindables(child, model, found, depth + 1); });
  }

  // The DirectionalLights among `children` light them and their descendants (VRML97 §6.16).
  LightList scoped_lights(const std::vector<NodePtr>& children, const glm::mat4& model, const LightList& outer) {
    std::vector<Light> added;
    for (const auto& child : children) {
      const Node* node = drawn_node(child);
      if (node != nullptr && !node->is_proto_instance() && is(*node, Kind::DirectionalLight) && light_on(*node))
        added.push_back(light_of(*node, model));
    }
    if (added.empty()) return outer;
    auto lights = std::make_shared<std::vector<Light>>(outer ? *outer : std::vector<Light>{});
    lights->insert(lights->end(), added.begin(), added.end());
    return lights;
  }

  void visit_children(const std::vector<NodePtr>& children, LayerPlan& layer, const State& state) {
    State inner = state;
    inner.lights = scoped_lights(children, state.model, state.lights);
    for (const auto& child : children) visit(child, layer, inner);
  }

  void visit(const NodePtr& node_ptr, LayerPlan& layer, const State& outer) {
    const NodePtr node_shared = drawn_ptr(node_ptr);
    if (!node_shared) return;
    Node& node = *node_shared;
    if (node.is_proto_instance()) return;  // an EXTERNPROTO instance: nothing to draw
    if (outer.depth > max_depth) {
      warn(fmt::format("the scene is deeper than {} nodes: the nodes below are not drawn", max_depth));
      return;
    }
    State state = outer;
    ++state.depth;
    switch (kind_of(node)) {
      case Kind::Group:
      case Kind::Anchor:
      case Kind::Collision:  // the proxy is for collision only and is never drawn
        visit_children(node_list(node, "children"), layer, state);
        return;
      case Kind::OrderedGroup:
        visit_ordered(node, layer, state);
        return;
      case Kind::Transform:
        state.model *= transform_matrix(node);
        visit_children(node_list(node, "children"), layer, state);
        return;
      case Kind::Transform2D:
        state.model *= transform2d_matrix(node);
        visit_children(node_list(node, "children"), layer, state);
        return;
      case Kind::TransformMatrix2D:
        state.model *= transform_matrix2d_matrix(node);
        visit_children(node_list(node, "children"), layer, state);
        return;
      case Kind::Billboard:
        state.model *= billboard_rotation(node, layer, state.model);
        visit_children(node_list(node, "children"), layer, state);
        return;
      case Kind::Switch: {
        const auto& choice = node_list(node, "choice");
        const std::int32_t which = field_or(node, "whichChoice", std::int32_t{-1});
        if (which >= 0 && std::size_t(which) < choice.size()) visit(choice[std::size_t(which)], layer, state);
        return;
      }
      case Kind::LOD:
        visit_lod(node, layer, state);
        return;
      case Kind::Face:
        visit_children(node_list(node, "renderedFace"), layer, state);
        return;
      case Kind::Inline:
        visit_inline(node, layer, state);
        return;
      case Kind::Layer2D:
      case Kind::Layer3D:
        visit_layer(node, layer, state);
        return;
      case Kind::Shape:
        visit_shape(node, layer, state);
        return;
      case Kind::Form:
      case Kind::Layout:
      case Kind::PathLayout:
        warn(fmt::format("{} does not lay out its children: they are drawn where they are", node.type_name()));
        visit_children(node_list(node, "children"), layer, state);
        return;
      case Kind::Sound:
      case Kind::Sound2D:
      case Kind::AudioSource:
      case Kind::AudioClip:
      case Kind::AudioBuffer:
      case Kind::WideSound:
        warn("sound is not played");
        return;
      case Kind::Script:
        return;
      default:
        break;
    }
    // Other grouping nodes (ColorTransform, Clipper2D…) draw their children without their effect;
    // the rest (sensors, interpolators, WorldInfo, the bindables found before) draw nothing.
    if (const auto* children = node.get_if<std::vector<NodePtr>>("children")) {
      warn(fmt::format("{} draws its children without its own effect", node.type_name()));
      visit_children(*children, layer, state);
    }
  }

  // 14496-1 OrderedGroup: children are drawn by increasing `order`, which matters in 2-D.
  void visit_ordered(const Node& node, LayerPlan& layer, const State& state) {
    const auto& children = node_list(node, "children");
    const auto* order = node.get_if<std::vector<float>>("order");
    if (order == nullptr || order->size() != children.size()) {
      visit_children(children, layer, state);
      return;
    }
    std::vector<std::size_t> sequence(children.size());
    for (std::size_t i = 0; i < sequence.size(); ++i) sequence[i] = i;
    std::stable_sort(sequence.begin(), sequence.end(), [&](std::size_t a, std::size_t b) { return (*order)[a] < (*order)[b]; });
    std::vector<NodePtr> sorted;
    sorted.reserve(children.size());
    for (const auto index : sequence) sorted.push_back(children[index]);
    visit_children(sorted, layer, state);
  }

  // VRML97 §6.6: rotates the local z axis toward the viewer around axisOfRotation, or (axis 0 0 0)
  // faces the viewer with the local y axis along the viewer's up.
  glm::mat4 billboard_rotation(const Node& node, const LayerPlan& layer, const glm::mat4& model) {
    const glm::mat4 to_local = glm::inverse(model);
    const glm::vec3 viewer = glm::vec3(to_local * glm::vec4(layer.camera, 1));
    const glm::vec3 axis = to_glm(field_or(node, "axisOfRotation", bifs::Vec3f{0, 1, 0}));
    if (glm::length(axis) < 1e-12f) {
      const float distance = glm::length(viewer);
      if (distance < 1e-12f) return glm::mat4(1.0f);
      const glm::vec3 z = viewer / distance;
      glm::vec3 up = glm::mat3(to_local) * layer.camera_up;
      glm::vec3 x = glm::cross(up, z);
      if (glm::length(x) < 1e-12f) return glm::mat4(1.0f);
      x = glm::normalize(x);
      const glm::vec3 y = glm::cross(z, x);
      return glm::mat4(glm::vec4(x, 0), glm::vec4(y, 0), glm::vec4(z, 0), glm::vec4(0, 0, 0, 1));
    }
    const glm::vec3 a = glm::normalize(axis);
    const glm::vec3 to_viewer = viewer - glm::dot(viewer, a) * a;
    const glm::vec3 z_axis = glm::vec3(0, 0, 1) - a.z * a;
    if (glm::length(to_viewer) < 1e-12f || glm::length(z_axis) < 1e-12f) return glm::mat4(1.0f);
    const float angle = std::atan2(glm::dot(a, glm::cross(z_axis, to_viewer)), glm::dot(z_axis, to_viewer));
    return glm::rotate(glm::mat4(1.0f), angle, a);
  }

  // VRML97 §6.26: level i is drawn while range[i-1] <= distance < range[i]; with no ranges, level 0.
  void visit_lod(const Node& node, LayerPlan& layer, const State& state) {
    const auto& levels = node_list(node, "level");
    if (levels.empty()) return;
    const auto* ranges = node.get_if<std::vector<float>>("range");
    std::size_t chosen = 0;
    if (ranges != nullptr && !ranges->empty()) {
      const glm::vec3 center = to_glm(field_or(node, "center", bifs::Vec3f{}));
      const glm::vec3 viewer = glm::vec3(glm::inverse(state.model) * glm::vec4(layer.camera, 1));
      const float distance = glm::length(viewer - center);
      while (chosen < ranges->size() && distance >= (*ranges)[chosen]) ++chosen;
      chosen = std::min(chosen, levels.size() - 1);
    }
    visit(levels[chosen], layer, state);
  }

  void visit_inline(const Node& node, LayerPlan& layer, const State& state) {
    if (!services->inline_scene) return;
    bifs::SceneGraph* scene = services->inline_scene(node);
    if (scene == nullptr || !scene->root()) return;
    if (inline_depth >= 8) {
      warn("Inline scenes nest deeper than 8: the deeper ones are not drawn");
      return;
    }
    subscribe(*scene);
    ++inline_depth;
    visit(scene->root(), layer, state);
    --inline_depth;
  }

  // A Layer2D/Layer3D: its own viewport (its size, centred where its parent places it, -1 for the
  // parent's), bindables and drawing, painted over what its parent drew before it (14496-1 §9).
  void visit_layer(const Node& node, LayerPlan& parent, const State& state) {
    auto sub = std::make_unique<LayerPlan>();
    sub->three_d = is(node, Kind::Layer3D);
    sub->pixel_metric = parent.pixel_metric;
    sub->unit_scale = parent.unit_scale;
    sub->scene_pixels_per_unit = parent.scene_pixels_per_unit;
    glm::vec2 size = to_glm(field_or(node, "size", bifs::Vec2f{-1, -1}));
    if (size.x < 0) size.x = parent.size.x;
    if (size.y < 0) size.y = parent.size.y;
    sub->size = size;
    // The layer's corners through the parent's transform give its rectangle in the frame.
    const glm::mat4 to_frame = parent.projection * parent.view * state.model;
    glm::vec2 low(std::numeric_limits<float>::max()), high(std::numeric_limits<float>::lowest());
    for (const glm::vec2 corner : {glm::vec2(-0.5f, -0.5f), glm::vec2(0.5f, -0.5f), glm::vec2(0.5f, 0.5f), glm::vec2(-0.5f, 0.5f)}) {
      const glm::vec4 clip = to_frame * glm::vec4(corner * size, 0, 1);
      const glm::vec2 ndc = glm::vec2(clip) / (std::abs(clip.w) > 1e-12f ? clip.w : 1.0f);
      const glm::vec2 pixel(parent.viewport.x + (ndc.x + 1) * 0.5f * parent.viewport.width,
                            parent.viewport.y + (ndc.y + 1) * 0.5f * parent.viewport.height);
      low = glm::min(low, pixel);
      high = glm::max(high, pixel);
    }
    sub->viewport = {low.x, low.y, high.x - low.x, high.y - low.y};
    if (!(sub->viewport.width > 0.5f && sub->viewport.height > 0.5f)) return;
    sub->unit_scale = sub->viewport.width / std::max(size.x, 1e-6f);
    const auto& children = node_list(node, "children");
    Bindables& bindables = sub->bindables;
    for (const auto& child : children) find_bindables(child, glm::mat4(1.0f), bindables, state.depth + 1);
    const auto take = [&](const char* field, NodePtr& slot) {
      if (NodePtr given = drawn_ptr(node_field(node, field)); given && !given->is_proto_instance()) slot = std::move(given);
    };
    take("background", bindables.background);
    take("fog", bindables.fog);
    take("navigationInfo", bindables.navigation);
    if (NodePtr viewpoint = drawn_ptr(node_field(node, "viewpoint")); viewpoint && !viewpoint->is_proto_instance()) {
      bindables.viewpoint = std::move(viewpoint);
      bindables.viewpoint_model = glm::mat4(1.0f);
    }
    set_up_camera(*sub);
    set_up_fog(*sub);
    prepare_background_texture(*sub);
    State inner;
    inner.depth = state.depth + 1;
    visit_children(children, *sub, inner);
    DrawItem item;
    item.layer = std::move(sub);
    parent.items.push_back(std::move(item));
  }

  Surface surface_of(const Node* appearance, bool three_d_layer, bool lines_or_points) {
    Surface surface;
    if (appearance == nullptr) return surface;
    const Node* material = drawn_node(node_field(*appearance, "material"));
    if (material != nullptr && material->is_proto_instance()) material = nullptr;
    if (material != nullptr && is(*material, Kind::Material)) {
      surface.diffuse = to_glm(field_or(*material, "diffuseColor", bifs::Color{0.8f, 0.8f, 0.8f}));
      surface.emissive = to_glm(field_or(*material, "emissiveColor", bifs::Color{}));
      surface.specular = to_glm(field_or(*material, "specularColor", bifs::Color{}));
      surface.ambient_intensity = field_or(*material, "ambientIntensity", 0.2f);
      surface.shininess = std::clamp(field_or(*material, "shininess", 0.2f), 0.0f, 1.0f);
      surface.alpha = 1 - std::clamp(field_or(*material, "transparency", 0.0f), 0.0f, 1.0f);
      if (lines_or_points) {
        surface.unlit_color = surface.emissive;  // VRML97 §6.24: lines and points take the emissive color
      } else if (three_d_layer) {
        surface.lit = true;
      } else {
        surface.unlit_color = glm::min(surface.diffuse + surface.emissive, glm::vec3(1.0f));
      }
    } else if (material != nullptr && is(*material, Kind::Material2D)) {
      // 14496-1 Material2D: unlit; filled FALSE draws the outline only, in the line color.
      surface.unlit_color = to_glm(field_or(*material, "emissiveColor", bifs::Color{0.8f, 0.8f, 0.8f}));
      surface.alpha = 1 - std::clamp(field_or(*material, "transparency", 0.0f), 0.0f, 1.0f);
      surface.fill = field_or(*material, "filled", false);
      surface.line_color = surface.unlit_color;
      surface.outline = !surface.fill;
      if (const Node* line = drawn_node(node_field(*material, "lineProps")); line != nullptr && !line->is_proto_instance()) {
        surface.outline = true;
        surface.line_color = to_glm(field_or(*line, "lineColor", bifs::Color{}));
        surface.line_width = std::max(field_or(*line, "width", 1.0f), 0.0f);
        if (is(*line, Kind::XLineProperties))
          surface.alpha = 1 - std::clamp(field_or(*line, "transparency", 0.0f), 0.0f, 1.0f);
      }
    } else if (material != nullptr) {
      warn(fmt::format("{} is not applied", material->type_name()));
    }
    const NodePtr texture = drawn_ptr(node_field(*appearance, "texture"));
    if (texture && !texture->is_proto_instance()) {
      if (is(*texture, Kind::ImageTexture)) {
        const auto* urls = texture->get_if<std::vector<bifs::Url>>("url");
        surface.texture = urls != nullptr ? texture_for(texture, *urls) : nullptr;
      } else if (is(*texture, Kind::PixelTexture)) {
        surface.texture = texture_for(texture, {});
      } else if (is(*texture, Kind::MovieTexture)) {
        warn("MovieTexture is not drawn: video textures are not decoded");
      } else {
        warn(fmt::format("{} is not drawn", texture->type_name()));
      }
    }
    surface.texture_matrix = texture_matrix(drawn_node(node_field(*appearance, "textureTransform")));
    return surface;
  }

  void visit_shape(Node& shape, LayerPlan& layer, const State& state) {
    const NodePtr geometry = drawn_ptr(node_field(shape, "geometry"));
    if (!geometry || geometry->is_proto_instance()) return;
    const Node* appearance = drawn_node(node_field(shape, "appearance"));
    if (appearance != nullptr && appearance->is_proto_instance()) appearance = nullptr;
    if (is(*geometry, Kind::Text)) {
      warn("Text is not drawn: m4face has no fonts");
      return;
    }
    if (is(*geometry, Kind::Bitmap)) {
      visit_bitmap(*geometry, appearance, layer, state);
      return;
    }
    if (!is_tessellated_geometry(*geometry)) {
      warn(fmt::format("{} is not drawn", geometry->type_name()));
      return;
    }
    const GpuMesh* mesh = mesh_for(geometry);
    if (mesh == nullptr) return;
    const bool lines_or_points = is(*geometry, Kind::IndexedLineSet) || is(*geometry, Kind::PointSet) ||
                                 is(*geometry, Kind::IndexedLineSet2D) || is(*geometry, Kind::PointSet2D);
    DrawItem item;
    item.mesh = mesh;
    item.model = state.model;
    item.surface = surface_of(appearance, layer.three_d, lines_or_points);
    if (lines_or_points) {
      // Lines and points are their own outline: `filled` does not apply, LineProperties color them.
      if (item.surface.outline) item.surface.unlit_color = item.surface.line_color;
      item.surface.fill = true;
      item.surface.outline = false;
    }
    item.lights = state.lights;
    item.transparent = item.surface.alpha < 1 || (item.surface.texture != nullptr && item.surface.texture->components() % 2 == 0);
    item.center = glm::vec3(state.model * glm::vec4(0, 0, 0, 1));
    layer.items.push_back(std::move(item));
  }

  // 14496-1 Bitmap: a rectangle the size of its texture in pixels, times `scale` (-1: 1).
  void visit_bitmap(const Node& bitmap, const Node* appearance, LayerPlan& layer, const State& state) {
    DrawItem item;
    item.surface = surface_of(appearance, false, false);
    item.surface.lit = false;
    if (item.surface.texture == nullptr) return;
    glm::vec2 scale = to_glm(field_or(bitmap, "scale", bifs::Vec2f{-1, -1}));
    if (scale.x <= 0) scale.x = 1;
    if (scale.y <= 0) scale.y = 1;
    const glm::vec2 size =
        glm::vec2(item.surface.texture->width(), item.surface.texture->height()) * scale / layer.scene_pixels_per_unit;
    item.mesh = &square();
    item.model = glm::scale(state.model, glm::vec3(size, 1));
    item.surface.fill = true;
    item.surface.outline = false;
    item.surface.unlit_color = glm::vec3(1.0f);
    item.center = glm::vec3(state.model * glm::vec4(0, 0, 0, 1));
    item.transparent = true;
    layer.items.push_back(std::move(item));
  }

  // ---- Cameras ----

  // The layer's view and projection from its bound Viewpoint (VRML97 §6.53), or the default one;
  // 2-D layers look at their size in layer units, centred (14496-1 §9 2-D coordinate system).
  void set_up_camera(LayerPlan& layer) {
    const float width = layer.viewport.width, height = layer.viewport.height;
    if (!layer.three_d) {
      const glm::vec2 half = layer.size * 0.5f;
      layer.projection = glm::ortho(-half.x, half.x, -half.y, half.y, -1e6f, 1e6f);
      layer.view = glm::mat4(1.0f);
      layer.camera = glm::vec3(0, 0, 1e5f);
      return;
    }
    const Bindables& bound = layer.bindables;
    float field_of_view = 0.785398f;
    glm::mat4 camera(1.0f);
    if (bound.viewpoint) {
      field_of_view = field_or(*bound.viewpoint, "fieldOfView", 0.785398f);
      camera = bound.viewpoint_model *
               glm::translate(glm::mat4(1.0f), to_glm(field_or(*bound.viewpoint, "position", bifs::Vec3f{0, 0, 10}))) *
               rotation_matrix(field_or(*bound.viewpoint, "orientation", bifs::Rotation{}));
    } else {
      // With pixel metrics the default camera sees the z = 0 plane one unit per scene pixel.
      const float distance = layer.pixel_metric ? layer.size.y * 0.5f / std::tan(field_of_view * 0.5f) : 10.0f;
      camera = glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, distance));
    }
    if (!(field_of_view > 1e-4f && field_of_view < 3.1415f)) field_of_view = 0.785398f;
    layer.view = glm::inverse(camera);
    layer.camera = glm::vec3(camera[3]);
    layer.camera_up = glm::normalize(glm::vec3(camera[1]));
    layer.headlight_direction = glm::vec3(camera * glm::vec4(0, 0, -1, 0));
    float near_plane = 0.125f, far_plane = 0;
    layer.headlight = true;
    if (bound.navigation) {
      layer.headlight = field_or(*bound.navigation, "headlight", true);
      const auto* avatar = bound.navigation->get_if<std::vector<float>>("avatarSize");
      if (avatar != nullptr && !avatar->empty() && (*avatar)[0] > 0) near_plane = (*avatar)[0] * 0.5f;
      far_plane = field_or(*bound.navigation, "visibilityLimit", 0.0f);
    }
    if (layer.pixel_metric) near_plane = std::max(near_plane, layer.size.y * 1e-3f);
    if (!(far_plane > near_plane)) far_plane = std::max(near_plane * 1e5f, layer.pixel_metric ? layer.size.y * 100 : 1e4f);
    // fieldOfView spans the smaller of the viewport's sides (VRML97 §6.53).
    const float aspect = width / std::max(height, 1.0f);
    const float vertical = aspect >= 1 ? field_of_view : 2 * std::atan(std::tan(field_of_view * 0.5f) / aspect);
    layer.projection = glm::perspective(vertical, aspect, near_plane, far_plane);
  }

  // ---- Drawing ----

  // The lights of one shape in eye space: the headlight, its scoped DirectionalLights, then the
  // layer's Point and SpotLights, at most kMaxLights.
  std::vector<Light> lights_of(const DrawItem& item, const LayerPlan& layer) {
    std::vector<Light> lights;
    if (layer.headlight) {
      Light headlight;  // VRML97 §6.29: a white directional light along the view direction
      headlight.direction = layer.headlight_direction;
      lights.push_back(headlight);
    }
    if (item.lights) lights.insert(lights.end(), item.lights->begin(), item.lights->end());
    lights.insert(lights.end(), layer.bindables.global_lights.begin(), layer.bindables.global_lights.end());
    if (lights.size() > kMaxLights) {
      warn(fmt::format("a shape is lit by more than {} lights: the others are ignored", kMaxLights));
      lights.resize(kMaxLights);
    }
    return lights;
  }

  void set_lights(const ShapeProgram& p, const std::vector<Light>& lights, const LayerPlan& layer) {
    if (lights.empty()) return;
    int types[kMaxLights] = {};
    float ambient[kMaxLights] = {}, intensity[kMaxLights] = {}, radius[kMaxLights] = {}, beam[kMaxLights] = {},
          cut_off[kMaxLights] = {};
    glm::vec3 color[kMaxLights], position[kMaxLights], direction[kMaxLights], attenuation[kMaxLights];
    for (std::size_t i = 0; i < lights.size(); ++i) {
      const Light& light = lights[i];
      types[i] = int(light.type);
      ambient[i] = light.ambient;
      intensity[i] = light.intensity;
      radius[i] = light.radius;
      beam[i] = light.beam_width;
      cut_off[i] = light.cut_off;
      color[i] = light.color;
      position[i] = glm::vec3(layer.view * glm::vec4(light.position, 1));
      direction[i] = glm::normalize(glm::mat3(layer.view) * light.direction);
      attenuation[i] = light.attenuation;
    }
    const auto count = GLsizei(lights.size());
    gl.Uniform3fv(p.light_color, count, glm::value_ptr(color[0]));
    gl.Uniform1fv(p.light_ambient, count, ambient);
    gl.Uniform1fv(p.light_intensity, count, intensity);
    gl.Uniform3fv(p.light_direction, count, glm::value_ptr(direction[0]));
    if (p.light_type < 0) return;  // a variant with directional lights only
    gl.Uniform1iv(p.light_type, count, types);
    gl.Uniform3fv(p.light_position, count, glm::value_ptr(position[0]));
    gl.Uniform3fv(p.light_attenuation, count, glm::value_ptr(attenuation[0]));
    gl.Uniform1fv(p.light_radius, count, radius);
    gl.Uniform1fv(p.light_beam_width, count, beam);
    gl.Uniform1fv(p.light_cut_off, count, cut_off);
  }

  // The program of a variant, built the first time it is needed; nullptr (with a warning) when the
  // driver refuses it.
  const ShapeProgram* program_for(const ShapeVariant& variant) {
    const auto key = variant.key();
    if (auto found = shape_programs.find(key); found != shape_programs.end()) return &found->second;
    auto built = build_shape_program(gl, variant);
    if (!built) {
      warn(fmt::format("a shape is not drawn: {}", built.error().describe()));
      return nullptr;
    }
    return &(shape_programs[key] = *built);
  }

  float line_pixels(const Surface& surface, const LayerPlan& layer, float pixels_per_unit) const {
    if (surface.line_width < 0 || layer.three_d) return 1.0f;
    return std::clamp(surface.line_width * pixels_per_unit, 1.0f, max_line_width);
  }

  // Binds a variant's program with the uniforms every shape sets.
  const ShapeProgram* begin_shape(const ShapeVariant& variant, const DrawItem& item, const LayerPlan& layer) {
    const ShapeProgram* p = program_for(variant);
    if (p == nullptr) return nullptr;
    gl.UseProgram(p->name);
    gl.UniformMatrix4fv(p->projection, 1, GL_FALSE, glm::value_ptr(layer.projection));
    const glm::mat4 model_view = layer.view * item.model;
    gl.UniformMatrix4fv(p->model_view, 1, GL_FALSE, glm::value_ptr(model_view));
    const glm::mat3 normal_matrix = glm::inverseTranspose(glm::mat3(model_view));
    gl.UniformMatrix3fv(p->normal_matrix, 1, GL_FALSE, glm::value_ptr(normal_matrix));
    gl.UniformMatrix3fv(p->texture_matrix, 1, GL_FALSE, glm::value_ptr(item.surface.texture_matrix));
    gl.Uniform1f(p->point_size, 1.0f);
    gl.Uniform1f(p->alpha, item.surface.alpha);
    if (variant.fog != 0) {
      gl.Uniform3fv(p->fog_color, 1, glm::value_ptr(layer.fog_color));
      gl.Uniform1f(p->fog_range, layer.fog_range);
    }
    return p;
  }

  void draw_item(const DrawItem& item, const LayerPlan& layer) {
    const Surface& s = item.surface;
    const GpuMesh& mesh = *item.mesh;
    // A 2-D shape in a 3-D layer faces +z (14496-1: 2-D geometry in the local z = 0 plane).
    if (!mesh.has_normals()) gl.VertexAttrib4f(1, 0, 0, 1, 0);
    if (!mesh.has_colors()) gl.VertexAttrib4f(2, 1, 1, 1, 1);
    if (!mesh.has_texcoords()) gl.VertexAttrib4f(3, 0, 0, 0, 0);
    // Blending costs a framebuffer read per fragment on llvmpipe: only what is see-through blends.
    if (item.transparent) gl.Enable(GL_BLEND);
    else gl.Disable(GL_BLEND);
    const float pixels_per_unit = layer.unit_scale * std::sqrt(std::abs(glm::determinant(glm::mat2(item.model))));
    if (s.fill) {
      ShapeVariant variant;
      variant.lit = s.lit && layer.three_d && (mesh.has_normals() || mesh.triangle_count() > 0);
      const bool textured = s.texture != nullptr && mesh.has_texcoords();
      variant.texture_mode = textured ? (s.texture->components() >= 3 ? 2 : 1) : 0;
      variant.texture_alpha = textured && s.texture->components() % 2 == 0;
      variant.vertex_color = mesh.has_colors();
      variant.fog = layer.fog_type;
      std::vector<Light> lights;
      if (variant.lit) {
        lights = lights_of(item, layer);
        variant.light_count = std::uint8_t(lights.size());
        variant.positional = std::any_of(lights.begin(), lights.end(), [](const Light& l) { return l.type != LightType::Directional; });
        variant.specular = s.specular != glm::vec3(0.0f);
      }
      if (const ShapeProgram* p = begin_shape(variant, item, layer)) {
        gl.Uniform3fv(p->diffuse, 1, glm::value_ptr(s.diffuse));
        gl.Uniform3fv(p->emissive, 1, glm::value_ptr(s.emissive));
        gl.Uniform3fv(p->specular, 1, glm::value_ptr(s.specular));
        gl.Uniform1f(p->ambient_intensity, s.ambient_intensity);
        gl.Uniform1f(p->shininess, s.shininess);
        gl.Uniform3fv(p->unlit_color, 1, glm::value_ptr(s.unlit_color));
        if (textured) {
          gl.Uniform1i(p->texture, 0);
          s.texture->bind(GL_TEXTURE0);
        }
        set_lights(*p, lights, layer);
        // Lit 3-D shapes cull their back faces (VRML97 §4.6.3 solid; the geometry sets its winding).
        if (variant.lit && mesh.solid()) gl.Enable(GL_CULL_FACE);
        else gl.Disable(GL_CULL_FACE);
        gl.LineWidth(line_pixels(s, layer, pixels_per_unit));
        mesh.draw();
      }
    }
    if (s.outline && mesh.has_outline()) {
      ShapeVariant variant;
      variant.fog = layer.fog_type;
      if (const ShapeProgram* p = begin_shape(variant, item, layer)) {
        gl.Uniform3fv(p->unlit_color, 1, glm::value_ptr(s.line_color));
        gl.Disable(GL_CULL_FACE);
        gl.LineWidth(line_pixels(s, layer, pixels_per_unit));
        mesh.draw_outline();
      }
    }
    ++stats.shapes;
    stats.triangles += mesh.triangle_count();
  }

  // The layer's bound Fog (VRML97 §6.19), none with visibilityRange 0 or in 2-D.
  void set_up_fog(LayerPlan& layer) {
    const Node* fog = layer.bindables.fog.get();
    const float range = fog != nullptr ? field_or(*fog, "visibilityRange", 0.0f) : 0.0f;
    if (!layer.three_d || fog == nullptr || !(range > 0)) return;
    layer.fog_type = field_or(*fog, "fogType", std::string("LINEAR")) == "EXPONENTIAL" ? 2 : 1;
    layer.fog_color = to_glm(field_or(*fog, "color", bifs::Color{1, 1, 1}));
    layer.fog_range = range;
  }

  void draw_background(const LayerPlan& layer) {
    const Node* background = layer.bindables.background.get();
    if (background == nullptr) return;
    if (is(*background, Kind::Background2D)) {
      const glm::vec3 color = to_glm(field_or(*background, "backColor", bifs::Color{}));
      gl.ClearColor(color.r, color.g, color.b, 1);
      gl.Clear(GL_COLOR_BUFFER_BIT);
      return;
    }
    const auto* sky_angles = background->get_if<std::vector<float>>("skyAngle");
    const auto* sky_colors = background->get_if<std::vector<bifs::Color>>("skyColor");
    const auto* ground_angles = background->get_if<std::vector<float>>("groundAngle");
    const auto* ground_colors = background->get_if<std::vector<bifs::Color>>("groundColor");
    if (sky_colors == nullptr || sky_colors->empty()) return;
    for (const char* url_field : {"backUrl", "bottomUrl", "frontUrl", "leftUrl", "rightUrl", "topUrl"}) {
      const auto* urls = background->get_if<std::vector<bifs::Url>>(url_field);
      if (urls != nullptr && !urls->empty()) warn("Background images are not drawn: the sky and ground colors are");
    }
    // VRML97 §6.5: color i sits at angle i-1 (the first at 0); angles past the colors are ignored.
    const auto gradient = [](const std::vector<float>* angles, const std::vector<bifs::Color>& colors, float* out_angles,
                             glm::vec3* out_colors) {
      const std::size_t count = std::min({colors.size(), (angles != nullptr ? angles->size() : 0) + 1, kMaxGradientColors});
      for (std::size_t i = 0; i < count; ++i) {
        out_angles[i] = i == 0 ? 0.0f : (*angles)[i - 1];
        out_colors[i] = to_glm(colors[i]);
      }
      return GLsizei(count);
    };
    if (sky_colors->size() == 1 && (ground_colors == nullptr || ground_colors->empty())) {
      // One sky color and no ground is the same color everywhere: a clear, not a pass per pixel.
      const glm::vec3 color = to_glm(sky_colors->front());
      gl.ClearColor(color.r, color.g, color.b, 1);
      gl.Clear(GL_COLOR_BUFFER_BIT);
      return;
    }
    float sky_angle[kMaxGradientColors] = {}, ground_angle[kMaxGradientColors] = {};
    glm::vec3 sky_color[kMaxGradientColors], ground_color[kMaxGradientColors];
    const GLsizei sky = gradient(sky_angles, *sky_colors, sky_angle, sky_color);
    GLsizei ground = 0;
    if (ground_colors != nullptr && !ground_colors->empty())
      ground = gradient(ground_angles, *ground_colors, ground_angle, ground_color);
    const BackgroundProgram& p = background_program;
    gl.UseProgram(p.name);
    glm::mat4 rotation_only = layer.view;
    rotation_only[3] = glm::vec4(0, 0, 0, 1);
    const glm::mat4 inverse = glm::inverse(layer.projection * rotation_only);
    gl.UniformMatrix4fv(p.inverse_view_projection, 1, GL_FALSE, glm::value_ptr(inverse));
    gl.Uniform1i(p.sky_count, sky);
    gl.Uniform1fv(p.sky_angle, sky, sky_angle);
    gl.Uniform3fv(p.sky_color, sky, glm::value_ptr(sky_color[0]));
    gl.Uniform1i(p.ground_count, ground);
    if (ground > 0) {
      gl.Uniform1fv(p.ground_angle, ground, ground_angle);
      gl.Uniform3fv(p.ground_color, ground, glm::value_ptr(ground_color[0]));
    }
    gl.Disable(GL_DEPTH_TEST);
    gl.DepthMask(GL_FALSE);
    gl.Disable(GL_BLEND);
    gl.BindVertexArray(empty_vertex_array);
    gl.DrawArrays(GL_TRIANGLES, 0, 3);
    gl.DepthMask(GL_TRUE);
  }

  // Background2D's url: the image stretched over the layer (14496-1 Background2D).
  void draw_background_image(const LayerPlan& layer) {
    if (layer.background_texture == nullptr) return;
    DrawItem item;
    item.mesh = &square();
    item.model = glm::scale(glm::mat4(1.0f), glm::vec3(layer.size, 1));
    item.surface.texture = layer.background_texture;
    item.surface.alpha = 1;
    draw_item(item, layer);
  }

  void scissor_to(const Rect& rect) {
    const auto x = GLint(std::floor(rect.x)), y = GLint(std::floor(rect.y));
    const auto w = GLsizei(std::ceil(rect.x + rect.width)) - x, h = GLsizei(std::ceil(rect.y + rect.height)) - y;
    gl.Viewport(x, y, w, h);
    gl.Scissor(x, y, w, h);
  }

  void draw_layer(LayerPlan& layer) {
    scissor_to(layer.viewport);
    gl.Clear(GL_DEPTH_BUFFER_BIT);
    draw_background(layer);
    draw_background_image(layer);
    if (layer.three_d) gl.Enable(GL_DEPTH_TEST);
    else gl.Disable(GL_DEPTH_TEST);
    std::vector<const DrawItem*> transparent;
    for (auto& item : layer.items) {
      if (item.layer) {
        draw_layer(*item.layer);
        scissor_to(layer.viewport);
        if (layer.three_d) gl.Enable(GL_DEPTH_TEST);
        else gl.Disable(GL_DEPTH_TEST);
        continue;
      }
      // 3-D: transparent shapes after the opaque ones, far to near, not writing depth.
      if (layer.three_d && item.transparent) transparent.push_back(&item);
      else draw_item(item, layer);
    }
    if (!transparent.empty()) {
      std::stable_sort(transparent.begin(), transparent.end(), [&](const DrawItem* a, const DrawItem* b) {
        return (layer.view * glm::vec4(a->center, 1)).z < (layer.view * glm::vec4(b->center, 1)).z;
      });
      gl.DepthMask(GL_FALSE);
      for (const DrawItem* item : transparent) draw_item(*item, layer);
      gl.DepthMask(GL_TRUE);
    }
  }

  // The root layer: 2-D for an OrderedGroup or Layer2D root, 3-D otherwise (docs/DECISIONS.md C5).
  systems::Result<void> render(bifs::SceneGraph& graph, const SceneLayout& layout, const SceneServices& frame_services) {
    M4F_TRY(context.make_current());
    services = &frame_services;
    max_depth = graph.limits().max_node_depth;
    ++frame;
    stats.shapes = 0;
    stats.triangles = 0;
    subscribe(graph);
    mark_changed_meshes();
    drop_changed(textures);
    changed->clear();

    const float frame_width = float(context.width()), frame_height = float(context.height());
    const float scene_width = layout.width != 0 ? float(layout.width) : frame_width;
    const float scene_height = layout.height != 0 ? float(layout.height) : frame_height;
    const float fit = std::min(frame_width / scene_width, frame_height / scene_height);
    LayerPlan root;
    root.viewport = {(frame_width - scene_width * fit) * 0.5f, (frame_height - scene_height * fit) * 0.5f, scene_width * fit,
                     scene_height * fit};
    root.pixel_metric = layout.pixel_metric;
    // Without pixel metrics a 2-D unit is half the scene's smaller side (14496-1 §9; GPAC's min_hsize).
    const float unit = layout.pixel_metric ? 1.0f : std::min(scene_width, scene_height) * 0.5f;
    root.size = glm::vec2(scene_width, scene_height) / unit;
    root.unit_scale = root.viewport.width / root.size.x;
    root.scene_pixels_per_unit = unit;
    const Node* top = drawn_node(graph.root());
    root.three_d = top != nullptr && !top->is_proto_instance() && !is(*top, Kind::OrderedGroup) && !is(*top, Kind::Layer2D) &&
                   !is(*top, Kind::Transform2D) && !is(*top, Kind::Form) && !is(*top, Kind::Layout);
    if (graph.root()) find_bindables(graph.root(), glm::mat4(1.0f), root.bindables, 0);
    set_up_camera(root);
    set_up_fog(root);

    gl.Disable(GL_SCISSOR_TEST);
    gl.Viewport(0, 0, GLsizei(context.width()), GLsizei(context.height()));
    gl.ClearColor(0, 0, 0, 1);
    gl.ClearDepth(1);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    gl.Enable(GL_SCISSOR_TEST);
    gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    gl.Enable(GL_PROGRAM_POINT_SIZE);
    gl.DepthFunc(GL_LEQUAL);
    prepare_background_texture(root);
    if (graph.root()) {
      State state;
      visit(graph.root(), root, state);
    }
    draw_layer(root);
    gl.Disable(GL_SCISSOR_TEST);
    gl.BindVertexArray(0);
    drop_unused(meshes);
    drop_unused(textures);
    const GLenum error = gl.GetError();
    if (error != GL_NO_ERROR)
      return systems::make_error(systems::Errc::Invalid, fmt::format("OpenGL error 0x{:04x} while drawing", unsigned(error)));
    return {};
  }

  void prepare_background_texture(LayerPlan& layer) {
    const NodePtr& background = layer.bindables.background;
    if (!background || !is(*background, Kind::Background2D)) return;
    const auto* urls = background->get_if<std::vector<bifs::Url>>("url");
    if (urls != nullptr && !urls->empty()) layer.background_texture = texture_for(background, *urls);
  }
};

Renderer::Renderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Renderer::~Renderer() = default;

systems::Result<std::unique_ptr<Renderer>> Renderer::create(OffscreenContext& context, RenderOptions options) {
  if (context.gl() == nullptr)
    return systems::make_error(systems::Errc::Unsupported, "the renderer needs an OpenGL context (this backend has none)");
  M4F_TRY(context.make_current());
  auto impl = std::make_unique<Impl>(context, options);
  // The commonest variant is built now, so a driver that cannot compile the shaders fails here.
  ShapeVariant lit_by_headlight;
  lit_by_headlight.lit = true;
  lit_by_headlight.light_count = 1;
  M4F_TRY_ASSIGN(impl->shape_programs[lit_by_headlight.key()], build_shape_program(impl->gl, lit_by_headlight));
  M4F_TRY_ASSIGN(impl->background_program, build_background_program(impl->gl));
  impl->gl.GenVertexArrays(1, &impl->empty_vertex_array);
  float range[2] = {1, 1};
  impl->gl.GetFloatv(GL_ALIASED_LINE_WIDTH_RANGE, range);
  impl->max_line_width = std::max(range[1], 1.0f);
  return std::unique_ptr<Renderer>(new Renderer(std::move(impl)));
}

systems::Result<void> Renderer::render(bifs::SceneGraph& graph, const SceneLayout& layout, const SceneServices& services) {
  return impl_->render(graph, layout, services);
}

std::vector<std::string> Renderer::take_warnings() { return std::exchange(impl_->warnings, {}); }

const RenderStats& Renderer::stats() const { return impl_->stats; }

}  // namespace m4f::compositor
