// The scene renderer on hand-built graphs, drawn with OSMesa: 2-D units and pixel metrics, the
// VRML lighting model with the headlight, materials, transparency, Switch, LOD, Collision, a
// Layer3D in a 2-D scene, the 3-D Background, PixelTexture orientation, mesh caching with
// rebuilds on field changes and in-place vertex refreshes, and determinism.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <initializer_list>
#include <utility>
#include <vector>

#include "bifs/scene/scene_graph.hpp"
#include "compositor/backend/offscreen_context.hpp"
#include "compositor/render/renderer.hpp"

namespace {

using namespace m4f;
using namespace m4f::compositor;
using bifs::FieldValue;
using bifs::NodePtr;
using Rgba = std::array<int, 4>;

struct Field {
  const char* name;
  FieldValue value;
};

NodePtr make(bifs::SceneGraph& graph, const char* type, std::initializer_list<Field> fields = {}) {
  auto node = graph.create_node(type);
  EXPECT_TRUE(node) << type;
  for (const auto& field : fields) {
    const auto index = (*node)->field_index(field.name);
    EXPECT_TRUE(index) << type << "." << field.name;
    auto set = (*node)->set(*index, field.value);
    EXPECT_TRUE(set) << type << "." << field.name << ": " << (set ? "" : set.error().describe());
  }
  return *node;
}

void set_root(bifs::SceneGraph& graph, NodePtr root) {
  bifs::SceneContent content;
  content.root = std::move(root);
  ASSERT_TRUE(graph.replace_scene(std::move(content)));
}

struct Frame {
  std::uint32_t width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
  // (x, y) from the top-left corner, as in the image files.
  Rgba at(std::uint32_t x, std::uint32_t y) const {
    const std::size_t i = (std::size_t{y} * width + x) * 4;
    return {rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3]};
  }
};

class RendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto made = create_offscreen_context({Backend::OsMesa, 200, 200});
    ASSERT_TRUE(made) << made.error().describe();
    context_ = std::move(*made);
    auto renderer = Renderer::create(*context_);
    ASSERT_TRUE(renderer) << renderer.error().describe();
    renderer_ = std::move(*renderer);
  }

  Frame draw(bifs::SceneGraph& graph, SceneLayout layout = {200, 200, true}) {
    auto drawn = renderer_->render(graph, layout);
    EXPECT_TRUE(drawn) << (drawn ? "" : drawn.error().describe());
    auto pixels = context_->read_rgba();
    EXPECT_TRUE(pixels);
    Frame frame{context_->width(), context_->height(), {}};
    if (pixels) frame.rgba.assign(pixels->begin(), pixels->end());
    return frame;
  }

  std::unique_ptr<OffscreenContext> context_;
  std::unique_ptr<Renderer> renderer_;
};

void expect_near(Rgba actual, Rgba expected, int tolerance = 2) {
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(actual[std::size_t(i)], expected[std::size_t(i)], tolerance)
        << "channel " << i << " of (" << actual[0] << ", " << actual[1] << ", " << actual[2] << ", " << actual[3] << ")";
}

NodePtr shape2d(bifs::SceneGraph& graph, NodePtr geometry, bifs::Color color, bool filled = true) {
  auto material = make(graph, "Material2D", {{"emissiveColor", color}, {"filled", filled}});
  auto appearance = make(graph, "Appearance", {{"material", material}});
  return make(graph, "Shape", {{"appearance", appearance}, {"geometry", std::move(geometry)}});
}

TEST_F(RendererTest, AnEmptySceneIsBlack) {
  bifs::SceneGraph graph;
  const Frame frame = draw(graph);
  expect_near(frame.at(100, 100), {0, 0, 0, 255}, 0);
}

TEST_F(RendererTest, PixelMetricRectangleCoversItsSizeInPixelsAroundTheCentre) {
  bifs::SceneGraph graph;
  auto background = make(graph, "Background2D", {{"backColor", bifs::Color{0, 0, 1}}});
  auto rectangle = make(graph, "Rectangle", {{"size", bifs::Vec2f{100, 60}}});
  auto moved = make(graph, "Transform2D", {{"translation", bifs::Vec2f{20, 10}},
                                           {"children", std::vector<NodePtr>{shape2d(graph, rectangle, {1, 0, 0})}}});
  set_root(graph, make(graph, "OrderedGroup", {{"children", std::vector<NodePtr>{background, moved}}}));
  const Frame frame = draw(graph);
  // Centre (120, 90) in image rows from the top: x 70..170, y 60..120.
  expect_near(frame.at(120, 90), {255, 0, 0, 255}, 0);
  expect_near(frame.at(72, 62), {255, 0, 0, 255}, 0);
  expect_near(frame.at(168, 118), {255, 0, 0, 255}, 0);
  expect_near(frame.at(66, 90), {0, 0, 255, 255}, 0);
  expect_near(frame.at(174, 90), {0, 0, 255, 255}, 0);
  expect_near(frame.at(120, 56), {0, 0, 255, 255}, 0);
  expect_near(frame.at(120, 124), {0, 0, 255, 255}, 0);
}

TEST_F(RendererTest, WithoutPixelMetricsAUnitIsHalfTheSmallerSide) {
  bifs::SceneGraph graph;
  auto rectangle = make(graph, "Rectangle", {{"size", bifs::Vec2f{1, 1}}});
  set_root(graph, make(graph, "OrderedGroup", {{"children", std::vector<NodePtr>{shape2d(graph, rectangle, {1, 1, 1})}}}));
  const Frame frame = draw(graph, {200, 200, false});
  expect_near(frame.at(100, 100), {255, 255, 255, 255}, 0);
  expect_near(frame.at(52, 52), {255, 255, 255, 255}, 0);
  expect_near(frame.at(46, 100), {0, 0, 0, 255}, 0);
  expect_near(frame.at(154, 100), {0, 0, 0, 255}, 0);
}

TEST_F(RendererTest, ASceneIsScaledToFitTheFrameKeepingItsAspect) {
  bifs::SceneGraph graph;
  auto background = make(graph, "Background2D", {{"backColor", bifs::Color{1, 1, 1}}});
  set_root(graph, make(graph, "OrderedGroup", {{"children", std::vector<NodePtr>{background}}}));
  const Frame frame = draw(graph, {400, 200, true});  // 2:1 in a square frame: bars above and below
  expect_near(frame.at(100, 100), {255, 255, 255, 255}, 0);
  expect_near(frame.at(100, 10), {0, 0, 0, 255}, 0);
  expect_near(frame.at(100, 190), {0, 0, 0, 255}, 0);
  expect_near(frame.at(100, 55), {255, 255, 255, 255}, 0);
}

TEST_F(RendererTest, UnfilledMaterial2DDrawsTheOutlineOnly) {
  bifs::SceneGraph graph;
  auto rectangle = make(graph, "Rectangle", {{"size", bifs::Vec2f{100, 100}}});
  set_root(graph, make(graph, "OrderedGroup", {{"children", std::vector<NodePtr>{shape2d(graph, rectangle, {0, 1, 0}, false)}}}));
  const Frame frame = draw(graph);
  expect_near(frame.at(100, 100), {0, 0, 0, 255}, 0);
  int green = 0;
  for (std::uint32_t x = 45; x < 56; ++x) green += frame.at(x, 100)[1] > 200;
  EXPECT_GE(green, 1) << "the left edge at x = 50";
}

// Box seen face on from the default Viewpoint (0 0 10) by the headlight alone: the face takes
// diffuse × N·L = diffuse (VRML97 §4.14.4, the headlight's ambientIntensity is 0).
NodePtr lit_box(bifs::SceneGraph& graph, bifs::Color diffuse, float transparency = 0) {
  auto material = make(graph, "Material", {{"diffuseColor", diffuse}, {"transparency", transparency}});
  auto appearance = make(graph, "Appearance", {{"material", material}});
  auto box = make(graph, "Box", {{"size", bifs::Vec3f{4, 4, 4}}});
  return make(graph, "Shape", {{"appearance", appearance}, {"geometry", box}});
}

TEST_F(RendererTest, HeadlightLightsAFaceOnBoxWithItsDiffuseColor) {
  bifs::SceneGraph graph;
  set_root(graph, make(graph, "Group", {{"children", std::vector<NodePtr>{lit_box(graph, {1, 0.5f, 0.25f})}}}));
  const Frame frame = draw(graph);
  expect_near(frame.at(100, 100), {255, 128, 64, 255});
  expect_near(frame.at(2, 2), {0, 0, 0, 255}, 0);
}

TEST_F(RendererTest, HeadlightOffLeavesOnlyTheEmissiveColor) {
  bifs::SceneGraph graph;
  auto navigation = make(graph, "NavigationInfo", {{"headlight", false}});
  set_root(graph, make(graph, "Group", {{"children", std::vector<NodePtr>{navigation, lit_box(graph, {1, 1, 1})}}}));
  const Frame frame = draw(graph);
  expect_near(frame.at(100, 100), {0, 0, 0, 255}, 0);
}

TEST_F(RendererTest, ADirectionalLightFromTheSideAddsItsShare) {
  bifs::SceneGraph graph;
  auto navigation = make(graph, "NavigationInfo", {{"headlight", false}});
  // 60° off the face normal: N·L = 0.5.
  const float s = std::sin(3.14159265f / 3), c = std::cos(3.14159265f / 3);
  auto light = make(graph, "DirectionalLight", {{"direction", bifs::Vec3f{-s, 0, -c}}});
  set_root(graph, make(graph, "Group", {{"children", std::vector<NodePtr>{navigation, light, lit_box(graph, {1, 1, 1})}}}));
  const Frame frame = draw(graph);
  expect_near(frame.at(100, 100), {128, 128, 128, 255});
}

TEST_F(RendererTest, TransparencyBlendsOverTheBackground) {
  bifs::SceneGraph graph;
  auto background = make(graph, "Background", {{"skyColor", std::vector<bifs::Color>{{0, 0, 1}}}});
  set_root(graph, make(graph, "Group", {{"children", std::vector<NodePtr>{background, lit_box(graph, {1, 0, 0}, 0.5f)}}}));
  const Frame frame = draw(graph);
  expect_near(frame.at(100, 100), {128, 0, 128, 255});
  expect_near(frame.at(2, 2), {0, 0, 255, 255}, 0);
}

TEST_F(RendererTest, BackgroundSkyAndGroundSplitAtTheHorizon) {
  bifs::SceneGraph graph;
  auto background = make(graph, "Background", {{"skyColor", std::vector<bifs::Color>{{0, 1, 0}}},
                                               {"groundColor", std::vector<bifs::Color>{{1, 0, 0}, {1, 0, 0}}},
                                               {"groundAngle", std::vector<float>{1.5707963f}}});
  set_root(graph, make(graph, "Group", {{"children", std::vector<NodePtr>{background}}}));
  const Frame frame = draw(graph);
  expect_near(frame.at(100, 20), {0, 255, 0, 255}, 0);
  expect_near(frame.at(100, 180), {255, 0, 0, 255}, 0);
}

TEST_F(RendererTest, SwitchDrawsOnlyItsChoice) {
  bifs::SceneGraph graph;
  auto which = make(graph, "Switch", {{"choice", std::vector<NodePtr>{lit_box(graph, {1, 1, 1})}}, {"whichChoice", std::int32_t{-1}}});
  set_root(graph, make(graph, "Group", {{"children", std::vector<NodePtr>{which}}}));
  expect_near(draw(graph).at(100, 100), {0, 0, 0, 255}, 0);
  ASSERT_TRUE(graph.set_field(*which, *which->field_index("whichChoice"), std::int32_t{0}));
  expect_near(draw(graph).at(100, 100), {255, 255, 255, 255});
}

TEST_F(RendererTest, MeshesAreKeptAndRebuiltWhenTheirFieldsChange) {
  bifs::SceneGraph graph;
  auto shape = lit_box(graph, {1, 1, 1});
  set_root(graph, make(graph, "Group", {{"children", std::vector<NodePtr>{shape}}}));
  draw(graph);
  draw(graph);
  EXPECT_EQ(renderer_->stats().meshes_built, 1u);
  const NodePtr box = *shape->get_if<NodePtr>("geometry");
  ASSERT_TRUE(graph.set_field(*box, *box->field_index("size"), bifs::Vec3f{0.1f, 0.1f, 0.1f}));
  const Frame frame = draw(graph);
  EXPECT_EQ(renderer_->stats().meshes_built, 2u);
  expect_near(frame.at(60, 100), {0, 0, 0, 255}, 0);  // the smaller box no longer reaches x = 60
}

TEST_F(RendererTest, AMeshWhosePointsAndNormalsMoveIsRefreshedAsItWouldBeBuilt) {
  bifs::SceneGraph graph;
  const SceneLayout kMetres{200, 200, false};  // 24 pixels a unit at z = 0
  auto coord = make(graph, "Coordinate", {{"point", std::vector<bifs::Vec3f>{{-2, -2, 0}, {2, -2, 0}, {2, 2, 0}, {-2, 2, 0}}}});
  auto normal = make(graph, "Normal", {{"vector", std::vector<bifs::Vec3f>(4, bifs::Vec3f{0, 0, 1})}});
  auto faces = make(graph, "IndexedFaceSet",
                    {{"coord", coord}, {"normal", normal}, {"coordIndex", std::vector<std::int32_t>{0, 1, 2, -1, 0, 2, 3, -1}}});
  auto appearance = make(graph, "Appearance", {{"material", make(graph, "Material")}});
  set_root(graph, make(graph, "Group", {{"children", std::vector<NodePtr>{make(graph, "Shape", {{"appearance", appearance}, {"geometry", faces}})}}}));
  draw(graph, kMetres);
  const auto move = [&](float shift, float tilt) {
    const std::vector<bifs::Vec3f> points{{-2 + shift, -2, 0}, {2 + shift, -2, 0}, {2 + shift, 2, 0}, {-2 + shift, 2, 0}};
    ASSERT_TRUE(graph.set_field(*coord, *coord->field_index("point"), points));
    ASSERT_TRUE(graph.set_field(*normal, *normal->field_index("vector"), std::vector<bifs::Vec3f>(4, bifs::Vec3f{tilt, 0, 1})));
  };
  move(1, 0.5f);  // the first change builds it again and keeps the build
  draw(graph, kMetres);
  EXPECT_EQ(renderer_->stats().meshes_built, 2u);
  move(-1, -0.7f);  // later ones rewrite its vertices
  const Frame refreshed = draw(graph, kMetres);
  EXPECT_EQ(renderer_->stats().meshes_built, 2u);
  EXPECT_EQ(renderer_->stats().meshes_refreshed, 1u);
  expect_near(refreshed.at(20, 100), {0, 0, 0, 255}, 0);  // the square now spans x = 28 to 124
  EXPECT_NE(refreshed.at(60, 100), (Rgba{0, 0, 0, 255}));

  // Any other field of the geometry builds it: the same pixels.
  ASSERT_TRUE(graph.set_field(*faces, *faces->field_index("solid"), true));
  const Frame built = draw(graph, kMetres);
  EXPECT_EQ(renderer_->stats().meshes_built, 3u);
  EXPECT_EQ(built.rgba, refreshed.rgba);

  // A face that collapses cannot be refreshed: built again, and not drawn.
  move(0, 0);
  draw(graph, kMetres);
  ASSERT_TRUE(graph.set_field(*coord, *coord->field_index("point"),
                              std::vector<bifs::Vec3f>{{-2, -2, 0}, {0, 0, 0}, {2, 2, 0}, {-2, 2, 0}}));
  const Frame collapsed = draw(graph, kMetres);
  EXPECT_EQ(renderer_->stats().meshes_built, 4u);
  EXPECT_EQ(renderer_->stats().meshes_refreshed, 2u);
  EXPECT_EQ(renderer_->stats().triangles, 1u);
  expect_near(collapsed.at(124, 124), {0, 0, 0, 255}, 0);  // the lower right half is gone
  EXPECT_NE(collapsed.at(76, 76), (Rgba{0, 0, 0, 255}));
}

TEST_F(RendererTest, PixelTextureStartsAtTheLowerLeft) {
  bifs::SceneGraph graph;
  // 2 x 2, rows bottom-up: red green / blue white.
  bifs::Image image{2, 2, 3, {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255}};
  auto texture = make(graph, "PixelTexture", {{"image", image}, {"repeatS", false}, {"repeatT", false}});
  auto appearance = make(graph, "Appearance", {{"texture", texture}});
  auto rectangle = make(graph, "Rectangle", {{"size", bifs::Vec2f{200, 200}}});
  auto shape = make(graph, "Shape", {{"appearance", appearance}, {"geometry", rectangle}});
  set_root(graph, make(graph, "OrderedGroup", {{"children", std::vector<NodePtr>{shape}}}));
  const Frame frame = draw(graph);
  expect_near(frame.at(10, 190), {255, 0, 0, 255}, 0);    // bottom left
  expect_near(frame.at(190, 190), {0, 255, 0, 255}, 0);   // bottom right
  expect_near(frame.at(10, 10), {0, 0, 255, 255}, 0);     // top left
  expect_near(frame.at(190, 10), {255, 255, 255, 255}, 0);
}

TEST_F(RendererTest, TextIsWarnedAboutOnce) {
  bifs::SceneGraph graph;
  auto text = make(graph, "Text", {{"string", std::vector<std::string>{"hello"}}});
  auto one = make(graph, "Shape", {{"geometry", text}});
  auto two = make(graph, "Shape", {{"geometry", text}});
  set_root(graph, make(graph, "OrderedGroup", {{"children", std::vector<NodePtr>{one, two}}}));
  draw(graph);
  draw(graph);
  const auto warnings = renderer_->take_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("Text is not drawn"), std::string::npos) << warnings[0];
}

TEST_F(RendererTest, TheSameSceneDrawsTheSameBytes) {
  bifs::SceneGraph graph;
  auto background = make(graph, "Background", {{"skyColor", std::vector<bifs::Color>{{0.2f, 0.3f, 0.4f}}}});
  auto sphere = make(graph, "Sphere", {{"radius", 3.0f}});
  auto material = make(graph, "Material", {{"diffuseColor", bifs::Color{0.9f, 0.6f, 0.3f}}, {"specularColor", bifs::Color{1, 1, 1}}});
  auto shape = make(graph, "Shape", {{"appearance", make(graph, "Appearance", {{"material", material}})}, {"geometry", sphere}});
  set_root(graph, make(graph, "Group", {{"children", std::vector<NodePtr>{background, shape}}}));
  const Frame first = draw(graph);
  const Frame second = draw(graph);
  EXPECT_EQ(first.rgba, second.rgba);
}

NodePtr unlit_box(bifs::SceneGraph& graph, bifs::Color color) {
  auto material = make(graph, "Material", {{"diffuseColor", bifs::Color{0, 0, 0}}, {"emissiveColor", color}});
  auto box = make(graph, "Box", {{"size", bifs::Vec3f{4, 4, 4}}});
  return make(graph, "Shape", {{"appearance", make(graph, "Appearance", {{"material", material}})}, {"geometry", box}});
}

// VRML97 §6.26: level 0 nearer than range[0], level 1 beyond it.
TEST_F(RendererTest, LodPicksItsLevelByTheViewersDistance) {
  bifs::SceneGraph graph;
  auto navigation = make(graph, "NavigationInfo", {{"headlight", false}});
  auto viewpoint = make(graph, "Viewpoint", {{"position", bifs::Vec3f{0, 0, 10}}});
  auto lod = make(graph, "LOD", {{"range", std::vector<float>{15}},
                                 {"level", std::vector<NodePtr>{unlit_box(graph, {1, 0, 0}), unlit_box(graph, {0, 1, 0})}}});
  set_root(graph, make(graph, "Group", {{"children", std::vector<NodePtr>{navigation, viewpoint, lod}}}));
  expect_near(draw(graph).at(100, 100), {255, 0, 0, 255}, 0);
  ASSERT_TRUE(graph.set_field(*viewpoint, *viewpoint->field_index("position"), bifs::Vec3f{0, 0, 20}));
  expect_near(draw(graph).at(100, 100), {0, 255, 0, 255}, 0);
}

TEST_F(RendererTest, CollisionDrawsItsChildrenButNotItsProxy) {
  bifs::SceneGraph graph;
  auto proxy = unlit_box(graph, {1, 0, 0});
  auto moved = make(graph, "Transform", {{"translation", bifs::Vec3f{3, 0, 0}}, {"children", std::vector<NodePtr>{unlit_box(graph, {0, 0, 1})}}});
  auto collision = make(graph, "Collision", {{"children", std::vector<NodePtr>{moved}}, {"proxy", proxy}});
  set_root(graph, make(graph, "Group", {{"children", std::vector<NodePtr>{collision}}}));
  const Frame frame = draw(graph, {200, 200, false});  // the default Viewpoint at 0 0 10
  expect_near(frame.at(100, 100), {0, 0, 0, 255}, 0);  // where the proxy would be
  expect_near(frame.at(150, 100), {0, 0, 255, 255}, 0);
}

// A Layer3D in a 2-D scene draws its 3-D children in its own rectangle, over the 2-D background.
TEST_F(RendererTest, Layer3DDrawsInItsRectangleOfTheTwoDimensionalScene) {
  bifs::SceneGraph graph;
  auto background = make(graph, "Background2D", {{"backColor", bifs::Color{0, 0, 1}}});
  auto sky = make(graph, "Background", {{"skyColor", std::vector<bifs::Color>{{0, 1, 0}}}});
  auto layer = make(graph, "Layer3D", {{"size", bifs::Vec2f{100, 100}}, {"children", std::vector<NodePtr>{sky}}});
  auto placed = make(graph, "Transform2D", {{"translation", bifs::Vec2f{-50, 50}}, {"children", std::vector<NodePtr>{layer}}});
  set_root(graph, make(graph, "OrderedGroup", {{"children", std::vector<NodePtr>{background, placed}}}));
  const Frame frame = draw(graph);
  expect_near(frame.at(50, 50), {0, 255, 0, 255}, 0);    // the layer: top-left quarter
  expect_near(frame.at(150, 150), {0, 0, 255, 255}, 0);  // the 2-D background elsewhere
  expect_near(frame.at(150, 50), {0, 0, 255, 255}, 0);
}

TEST(RendererCreate, TheNullBackendHasNoGl) {
  auto context = create_offscreen_context({Backend::Null, 8, 8});
  ASSERT_TRUE(context);
  auto renderer = Renderer::create(**context);
  ASSERT_FALSE(renderer);
  EXPECT_EQ(renderer.error().code, systems::Errc::Unsupported);
}

}  // namespace
