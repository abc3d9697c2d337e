// Tessellation of the geometry nodes (compositor/render/geometry): counts, normals and winding,
// creaseAngle, triangulation of concave faces, colour and texture bindings, the VRML97 default
// texture mappings, Extrusion's SCPs, the 2-D shapes of 14496-1 §9, bad indices and limits.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "bifs/scene/node.hpp"
#include "bifs/scene/scene_graph.hpp"
#include "compositor/render/geometry.hpp"

namespace m4f::compositor {
namespace {

using bifs::NodePtr;
using bifs::Vec2f;
using bifs::Vec3f;
using systems::Errc;

class Geometry : public ::testing::Test {
 protected:
  NodePtr make(std::string_view type) {
    auto node = graph_.create_node(type);
    EXPECT_TRUE(node.ok()) << type;
    return node.value();
  }
  void set(const NodePtr& node, std::string_view field, bifs::FieldValue value) {
    const auto index = node->field_index(field);
    ASSERT_TRUE(index.has_value()) << node->type_name() << " has no field " << field;
    const auto written = node->set(*index, std::move(value));
    ASSERT_TRUE(written.ok()) << written.error().describe();
  }
  NodePtr coordinate(std::vector<Vec3f> points) {
    NodePtr coord = make("Coordinate");
    set(coord, "point", std::move(points));
    return coord;
  }
  NodePtr coordinate_2d(std::vector<Vec2f> points) {
    NodePtr coord = make("Coordinate2D");
    set(coord, "point", std::move(points));
    return coord;
  }
  NodePtr colors(std::vector<bifs::Color> values) {
    NodePtr color = make("Color");
    set(color, "color", std::move(values));
    return color;
  }
  NodePtr face_set(std::vector<Vec3f> points, std::vector<std::int32_t> index) {
    NodePtr ifs = make("IndexedFaceSet");
    set(ifs, "coord", coordinate(std::move(points)));
    set(ifs, "coordIndex", std::move(index));
    return ifs;
  }
  GeometryResult build(const NodePtr& node, const GeometryOptions& options = {}) {
    auto result = build_geometry(*node, options);
    EXPECT_TRUE(result.ok()) << result.error().describe();
    return result.ok() ? std::move(result).value() : GeometryResult{};
  }

  bifs::SceneGraph graph_;
};

std::size_t triangle_count(const Mesh& mesh) { return mesh.indices.size() / 3; }

glm::vec3 corner(const Mesh& mesh, std::size_t triangle, int k) { return mesh.positions[mesh.indices[triangle * 3 + k]]; }

// Twice the triangle's area along its CCW normal.
glm::vec3 triangle_cross(const Mesh& mesh, std::size_t triangle) {
  return glm::cross(corner(mesh, triangle, 1) - corner(mesh, triangle, 0), corner(mesh, triangle, 2) - corner(mesh, triangle, 0));
}

double total_area(const Mesh& mesh) {
  double area = 0;
  for (std::size_t t = 0; t < triangle_count(mesh); ++t) area += 0.5 * glm::length(triangle_cross(mesh, t));
  return area;
}

// Every triangle winds counter-clockwise around its vertices' normals.
void expect_winding_follows_normals(const Mesh& mesh) {
  ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
  for (std::size_t t = 0; t < triangle_count(mesh); ++t) {
    const glm::vec3 cross = triangle_cross(mesh, t);
    if (glm::length(cross) < 1e-6f) continue;
    for (int k = 0; k < 3; ++k)
      EXPECT_GT(glm::dot(cross, mesh.normals[mesh.indices[t * 3 + k]]), 0.0f) << "triangle " << t;
  }
}

// Closed convex solids about the origin: each triangle faces away from it.
void expect_outward(const Mesh& mesh) {
  for (std::size_t t = 0; t < triangle_count(mesh); ++t) {
    const glm::vec3 centroid = (corner(mesh, t, 0) + corner(mesh, t, 1) + corner(mesh, t, 2)) / 3.0f;
    EXPECT_GT(glm::dot(triangle_cross(mesh, t), centroid), 0.0f) << "triangle " << t;
  }
}

void expect_near(const glm::vec3& actual, const glm::vec3& expected, float tolerance = 1e-5f) {
  EXPECT_NEAR(actual.x, expected.x, tolerance);
  EXPECT_NEAR(actual.y, expected.y, tolerance);
  EXPECT_NEAR(actual.z, expected.z, tolerance);
}

// The index of the vertex at `position` (and with `normal` when the mesh has normals).
std::size_t find_vertex(const Mesh& mesh, const glm::vec3& position, const glm::vec3& normal = glm::vec3(0)) {
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    if (glm::length(mesh.positions[v] - position) > 1e-5f) continue;
    if (normal != glm::vec3(0) && glm::length(mesh.normals[v] - normal) > 1e-5f) continue;
    return v;
  }
  ADD_FAILURE() << "no vertex at " << position.x << " " << position.y << " " << position.z;
  return 0;
}

const std::vector<Vec3f> kCubePoints = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                        {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
// Counter-clockwise seen from outside.
const std::vector<std::int32_t> kCubeFaces = {0, 3, 2, 1, -1, 4, 5, 6, 7, -1, 0, 1, 5, 4, -1,
                                              2, 3, 7, 6, -1, 0, 4, 7, 3, -1, 1, 2, 6, 5};

TEST_F(Geometry, KnowsTheGeometryNodesOnly) {
  EXPECT_TRUE(is_tessellated_geometry(*make("IndexedFaceSet")));
  EXPECT_TRUE(is_tessellated_geometry(*make("Curve2D")));
  EXPECT_FALSE(is_tessellated_geometry(*make("Transform")));
  const auto result = build_geometry(*make("Transform"));
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().code, Errc::Unsupported);
}

TEST_F(Geometry, APrototypeInstanceIsTheFirstNodeOfItsBody) {
  // PROTO Ball [ field SFFloat size 3 ] { Sphere { radius IS size } }
  auto proto = std::make_shared<bifs::Proto>();
  proto->id = 1;
  proto->name = "Ball";
  proto->interface.push_back({"size", bifs::FieldType::SFFloat, bifs::EventKind::Field, 3.0f});
  const NodePtr body = make("Sphere");
  proto->body.push_back(body);
  proto->is_bindings.push_back({body, std::uint16_t(*body->field_index("radius")), 0});
  ASSERT_TRUE(graph_.add_proto(proto).ok());
  const NodePtr ball = graph_.create_instance(proto).value();
  EXPECT_TRUE(is_tessellated_geometry(*ball));
  const GeometryResult result = build(ball);
  expect_near(result.mesh.bounds_max, {3, 3, 3});
  ASSERT_EQ(result.sources.size(), 2u);
  EXPECT_EQ(result.sources[0], ball.get());
  EXPECT_EQ(result.sources[1], ball->instance_body().front().get());
}

TEST_F(Geometry, BoxHasFourVerticesAFaceOutwardAndTexturedUpright) {
  NodePtr box = make("Box");
  set(box, "size", Vec3f{2, 4, 6});
  const GeometryResult result = build(box);
  const Mesh& mesh = result.mesh;
  EXPECT_EQ(mesh.positions.size(), 24u);
  EXPECT_EQ(triangle_count(mesh), 12u);
  EXPECT_TRUE(mesh.solid);
  expect_outward(mesh);
  expect_winding_follows_normals(mesh);
  expect_near(mesh.bounds_min, {-1, -2, -3});
  expect_near(mesh.bounds_max, {1, 2, 3});
  ASSERT_EQ(result.sources.size(), 1u);
  EXPECT_EQ(result.sources[0], box.get());
  // §6.4: the front upright with +Y up, the back seen from behind, the top with -Z up, the
  // bottom with +Z up.
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {-1, -2, 3}, {0, 0, 1})], glm::vec2(0, 0));
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {1, 2, 3}, {0, 0, 1})], glm::vec2(1, 1));
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {1, -2, -3}, {0, 0, -1})], glm::vec2(0, 0));
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {-1, 2, -3}, {0, 1, 0})], glm::vec2(0, 1));
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {-1, -2, -3}, {0, -1, 0})], glm::vec2(0, 0));
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {1, -2, 3}, {1, 0, 0})], glm::vec2(0, 0));
}

TEST_F(Geometry, SphereGridNormalsAndTheSeamAtTheBack) {
  NodePtr sphere = make("Sphere");
  set(sphere, "radius", 2.0f);
  GeometryOptions options;
  options.sphere_slices = 8;
  options.sphere_stacks = 4;
  const Mesh mesh = build(sphere, options).mesh;
  EXPECT_EQ(mesh.positions.size(), 9u * 5u);
  EXPECT_EQ(triangle_count(mesh), 2u * 8u * 3u);  // one triangle per slice at each pole
  expect_outward(mesh);
  expect_winding_follows_normals(mesh);
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) expect_near(mesh.normals[v] * 2.0f, mesh.positions[v]);
  // §6.44: s = 0 at -Z, counter-clockwise from above: -X at 0.25, +Z at 0.5; t = 0.5 at the equator.
  const Mesh& m = mesh;
  EXPECT_EQ(m.texcoords[find_vertex(m, {0, 0, -2})], glm::vec2(0, 0.5f));
  EXPECT_EQ(m.texcoords[find_vertex(m, {-2, 0, 0})], glm::vec2(0.25f, 0.5f));
  EXPECT_EQ(m.texcoords[find_vertex(m, {0, 0, 2})], glm::vec2(0.5f, 0.5f));
  expect_near(m.bounds_max, {2, 2, 2});
}

TEST_F(Geometry, CylinderPartsFollowTheirFlags) {
  NodePtr cylinder = make("Cylinder");
  set(cylinder, "radius", 0.5f);
  set(cylinder, "height", 3.0f);
  GeometryOptions options;
  options.circle_segments = 12;
  Mesh mesh = build(cylinder, options).mesh;
  EXPECT_EQ(triangle_count(mesh), 12u * 2 + 12 + 12);
  expect_outward(mesh);
  expect_winding_follows_normals(mesh);
  expect_near(mesh.bounds_min, {-0.5f, -1.5f, -0.5f});
  // Side normals are radial, cap normals axial; the top's texture is upright tilted to +Z.
  const std::size_t back_top_cap = find_vertex(mesh, {0, 1.5f, -0.5f}, {0, 1, 0});
  EXPECT_EQ(mesh.texcoords[back_top_cap], glm::vec2(0.5f, 1.0f));
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {0, -1.5f, -0.5f}, {0, -1, 0})], glm::vec2(0.5f, 0.0f));
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {0, 1.5f, 0.5f}, {0, 0, 1})], glm::vec2(0.5f, 1.0f));

  set(cylinder, "top", false);
  set(cylinder, "bottom", false);
  mesh = build(cylinder, options).mesh;
  EXPECT_EQ(triangle_count(mesh), 24u);
  for (const glm::vec3& normal : mesh.normals) EXPECT_NEAR(normal.y, 0.0f, 1e-6f);
}

TEST_F(Geometry, ConeSidesSlantOutwardToTheApex) {
  NodePtr cone = make("Cone");
  set(cone, "bottomRadius", 1.0f);
  set(cone, "height", 1.0f);
  GeometryOptions options;
  options.circle_segments = 16;
  Mesh mesh = build(cone, options).mesh;
  EXPECT_EQ(triangle_count(mesh), 32u);
  expect_outward(mesh);
  expect_winding_follows_normals(mesh);
  expect_near(mesh.bounds_max, {1, 0.5f, 1}, 1e-5f);
  // At 45° the slant's normal is half up, half out.
  expect_near(mesh.normals[find_vertex(mesh, {0, -0.5f, 1})], {0, std::sqrt(0.5f), std::sqrt(0.5f)});
  set(cone, "bottom", false);
  EXPECT_EQ(triangle_count(build(cone, options).mesh), 16u);
}

TEST_F(Geometry, CreaseAngleZeroIsFacetedAndPiIsSmooth) {
  NodePtr cube = face_set(kCubePoints, kCubeFaces);
  Mesh mesh = build(cube).mesh;
  EXPECT_EQ(mesh.positions.size(), 24u);  // each corner keeps its face's normal
  EXPECT_EQ(triangle_count(mesh), 12u);
  expect_outward(mesh);
  expect_winding_follows_normals(mesh);
  for (const glm::vec3& normal : mesh.normals) EXPECT_NEAR(std::abs(normal.x) + std::abs(normal.y) + std::abs(normal.z), 1.0f, 1e-6f);

  set(cube, "creaseAngle", 3.14f);
  mesh = build(cube).mesh;
  EXPECT_EQ(mesh.positions.size(), 8u);
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) expect_near(mesh.normals[v], mesh.positions[v] / std::sqrt(3.0f));

  set(cube, "creaseAngle", 1.5f);  // below the cube's 90° edges
  EXPECT_EQ(build(cube).mesh.positions.size(), 24u);
}

TEST_F(Geometry, CreaseAngleSmoothsShallowEdgesOnly) {
  // A strip of three quads bent by 10° then by 80°: with creaseAngle 0.5 the first edge is
  // smooth, the second a crease.
  const float c10 = std::cos(0.1745f), s10 = std::sin(0.1745f), c90 = std::cos(1.5708f), s90 = std::sin(1.5708f);
  NodePtr strip = face_set({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 1 + c10, s10}, {1, 1 + c10, s10},
                            {0, 1 + c10 + c90, s10 + s90}, {1, 1 + c10 + c90, s10 + s90}},
                           {0, 1, 3, 2, -1, 2, 3, 5, 4, -1, 4, 5, 7, 6});
  set(strip, "creaseAngle", 0.5f);
  const Mesh mesh = build(strip).mesh;
  expect_winding_follows_normals(mesh);
  // Row y = 1 is shared smoothly (one vertex per point); row 1 + cos10 is split in two.
  EXPECT_EQ(mesh.positions.size(), 2u + 2u + 4u + 2u);
}

TEST_F(Geometry, CcwFalseTurnsTheFrontAround) {
  NodePtr quad = face_set({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {0, 1, 2, 3});
  Mesh mesh = build(quad).mesh;
  expect_winding_follows_normals(mesh);
  EXPECT_GT(triangle_cross(mesh, 0).z, 0.0f);
  EXPECT_EQ(mesh.normals[0], glm::vec3(0, 0, 1));

  set(quad, "ccw", false);
  mesh = build(quad).mesh;
  expect_winding_follows_normals(mesh);
  EXPECT_LT(triangle_cross(mesh, 0).z, 0.0f);
  EXPECT_EQ(mesh.normals[0], glm::vec3(0, 0, -1));
  set(quad, "solid", false);
  EXPECT_FALSE(build(quad).mesh.solid);
}

// An L of three unit squares, not convex.
const std::vector<Vec3f> kLShape = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};

bool inside_l(const glm::vec3& p) { return p.x > 0 && p.y > 0 && p.x < 2 && p.y < 2 && !(p.x > 1 && p.y > 1); }

TEST_F(Geometry, ConcaveFaceIsEarClippedInsideItsOutline) {
  for (const bool tilted : {false, true}) {
    std::vector<Vec3f> points = kLShape;
    if (tilted)  // the same L on a slanted plane: the triangulation projects on its Newell plane
      for (Vec3f& p : points) p = {p.x, p.y * 0.6f, p.y * 0.8f};
    NodePtr ifs = face_set(points, {5, 4, 3, 2, 1, 0});  // clockwise: seen from -z
    set(ifs, "convex", false);
    set(ifs, "ccw", false);
    const Mesh mesh = build(ifs).mesh;
    EXPECT_EQ(triangle_count(mesh), 4u);
    EXPECT_NEAR(total_area(mesh), 3.0, 1e-5);
    expect_winding_follows_normals(mesh);
    for (std::size_t t = 0; t < triangle_count(mesh); ++t) {
      glm::vec3 centroid = (corner(mesh, t, 0) + corner(mesh, t, 1) + corner(mesh, t, 2)) / 3.0f;
      if (tilted) centroid.y = centroid.y / 0.6f;
      EXPECT_TRUE(inside_l(centroid)) << "triangle " << t << (tilted ? " (tilted)" : "");
    }
  }
}

TEST_F(Geometry, SelfIntersectingFaceEndsInAFanWithAWarning) {
  // A figure of eight with a larger counter-clockwise lobe: what is left after the ears of that
  // lobe turns the other way.
  NodePtr bowtie = face_set({{0, 0, 0}, {3, 1, 0}, {3, 0, 0}, {0, 3, 0}}, {0, 1, 2, 3});
  set(bowtie, "convex", false);
  const GeometryResult result = build(bowtie);
  EXPECT_GE(triangle_count(result.mesh), 1u);
  ASSERT_FALSE(result.warnings.empty());
  EXPECT_NE(result.warnings.back().find("fanned"), std::string::npos);
}

TEST_F(Geometry, AHugeConcaveFaceEndsInBoundedTime) {
  // A 20000-point star: ear clipping it whole takes some 10^8 point tests, past max_work.
  std::vector<Vec3f> points;
  std::vector<std::int32_t> index;
  for (int k = 0; k < 20000; ++k) {
    const float angle = float(k) * 6.2831853f / 20000, radius = k % 2 ? 0.5f : 1.0f;
    points.push_back({radius * std::cos(angle), radius * std::sin(angle), 0});
    index.push_back(k);
  }
  NodePtr star = face_set(points, index);
  set(star, "convex", false);
  GeometryOptions options;
  options.max_work = 1u << 22;
  const GeometryResult result = build(star, options);
  EXPECT_EQ(triangle_count(result.mesh), 20000u - 2u);
  ASSERT_EQ(result.warnings.size(), 1u);
  EXPECT_NE(result.warnings[0].find("work limit"), std::string::npos);
}

TEST_F(Geometry, ColorsPerFaceAndPerVertexSplitVertices) {
  NodePtr ifs = face_set({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {0, 1, 2, -1, 0, 2, 3, -1});
  set(ifs, "color", colors({{1, 0, 0}, {0, 0, 1}}));
  set(ifs, "colorPerVertex", false);
  set(ifs, "colorIndex", std::vector<std::int32_t>{1, 0});
  Mesh mesh = build(ifs).mesh;
  ASSERT_EQ(mesh.colors.size(), mesh.positions.size());
  EXPECT_EQ(mesh.positions.size(), 6u);  // the diagonal's two points carry both colours
  EXPECT_EQ(mesh.colors[mesh.indices[0]], glm::vec4(0, 0, 1, 1));
  EXPECT_EQ(mesh.colors[mesh.indices[3]], glm::vec4(1, 0, 0, 1));

  // Per vertex without colorIndex: coordIndex picks the colours.
  set(ifs, "color", colors({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}}));
  set(ifs, "colorPerVertex", true);
  set(ifs, "colorIndex", std::vector<std::int32_t>{});
  mesh = build(ifs).mesh;
  EXPECT_EQ(mesh.positions.size(), 4u);
  EXPECT_EQ(mesh.colors[find_vertex(mesh, {1, 1, 0})], glm::vec4(0, 0, 1, 1));
}

TEST_F(Geometry, GivenNormalsPerFaceAndThroughNormalIndex) {
  NodePtr ifs = face_set({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {0, 1, 2, -1, 0, 2, 3, -1});
  NodePtr normal = make("Normal");
  set(normal, "vector", std::vector<Vec3f>{{0, 0, 2}, {0, 1, 1}});
  set(ifs, "normal", normal);
  set(ifs, "normalPerVertex", false);
  set(ifs, "normalIndex", std::vector<std::int32_t>{1, 0});
  const GeometryResult result = build(ifs);
  const Mesh& mesh = result.mesh;
  expect_near(mesh.normals[mesh.indices[0]], {0, std::sqrt(0.5f), std::sqrt(0.5f)});
  expect_near(mesh.normals[mesh.indices[3]], {0, 0, 1});
  EXPECT_EQ(result.sources.size(), 3u);  // the IndexedFaceSet, its Coordinate and its Normal
}

TEST_F(Geometry, DefaultTexCoordsFollowTheBoundingBox) {
  // 4 wide in X, 2 high in Y: S along X over 0..1, T along Y over 0..0.5 (VRML97 §6.23).
  NodePtr ifs = face_set({{-2, 0, 0}, {2, 0, 0}, {2, 2, 0}, {-2, 2, 0}}, {0, 1, 2, 3});
  Mesh mesh = build(ifs).mesh;
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {-2, 0, 0})], glm::vec2(0, 0));
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {2, 2, 0})], glm::vec2(1, 0.5f));

  NodePtr texcoord = make("TextureCoordinate");
  set(texcoord, "point", std::vector<Vec2f>{{0, 0}, {0.5f, 0.5f}});
  set(ifs, "texCoord", texcoord);
  set(ifs, "texCoordIndex", std::vector<std::int32_t>{0, 1, 1, 0});
  mesh = build(ifs).mesh;
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {2, 2, 0})], glm::vec2(0.5f, 0.5f));
}

void expect_same_mesh(const Mesh& actual, const Mesh& expected) {
  EXPECT_EQ(actual.positions, expected.positions);
  EXPECT_EQ(actual.normals, expected.normals);
  EXPECT_EQ(actual.texcoords, expected.texcoords);
  EXPECT_EQ(actual.colors, expected.colors);
  EXPECT_EQ(actual.indices, expected.indices);
  EXPECT_EQ(actual.bounds_min, expected.bounds_min);
  EXPECT_EQ(actual.bounds_max, expected.bounds_max);
}

TEST_F(Geometry, RefreshedVerticesAreThoseOfANewBuild) {
  NodePtr ifs = face_set({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}, {2, 1, 0}}, {0, 1, 2, -1, 0, 2, 3, -1, 1, 4, 5, 2, -1});
  NodePtr normal = make("Normal");
  set(normal, "vector", std::vector<Vec3f>(6, Vec3f{0, 0, 2}));
  set(ifs, "normal", normal);
  GeometryResult result = build(ifs);
  ASSERT_TRUE(result.refresh.has_value());
  EXPECT_TRUE(result.refresh->default_texcoords);

  // Moved points and turned normals: the default mapping's box grows too.
  const NodePtr coord = *ifs->get_if<NodePtr>("coord");
  set(coord, "point", std::vector<Vec3f>{{0, 0, 0}, {1, 0, 0.5f}, {1, 1.5f, 0}, {-1, 1, 0}, {3, 0, 0}, {2, 1, 1}});
  set(normal, "vector", std::vector<Vec3f>{{0, 0, 1}, {0, 1, 1}, {1, 0, 1}, {0, 0, 3}, {0, -1, 1}, {0, 0, 1}});
  ASSERT_TRUE(refresh_vertices(result));
  expect_same_mesh(result.mesh, build(ifs).mesh);
  EXPECT_EQ(result.mesh.bounds_min, glm::vec3(-1, 0, 0));
}

TEST_F(Geometry, RefreshIsRefusedWhenTheBuildWouldDiffer) {
  NodePtr ifs = face_set({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {0, 1, 2, -1, 0, 2, 3, -1});
  NodePtr normal = make("Normal");
  set(normal, "vector", std::vector<Vec3f>(4, Vec3f{0, 0, 1}));
  set(ifs, "normal", normal);
  const NodePtr coord = *ifs->get_if<NodePtr>("coord");
  GeometryResult result = build(ifs);
  ASSERT_TRUE(result.refresh.has_value());
  const Mesh before = result.mesh;

  // A face that collapses to a line is no longer drawn: only a new build knows its triangles.
  set(coord, "point", std::vector<Vec3f>{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}});
  EXPECT_FALSE(refresh_vertices(result));
  EXPECT_EQ(build(ifs).mesh.indices.size(), 3u);
  // One more point, or a non-finite one.
  set(coord, "point", std::vector<Vec3f>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {5, 5, 5}});
  EXPECT_FALSE(refresh_vertices(result));
  set(coord, "point", std::vector<Vec3f>{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, std::numeric_limits<float>::infinity(), 0}});
  EXPECT_FALSE(refresh_vertices(result));
  expect_same_mesh(result.mesh, before);

  // Generated normals, normals per face and ear-clipped faces follow the points: no refresh.
  set(ifs, "normal", NodePtr{});
  EXPECT_FALSE(build(ifs).refresh.has_value());
  set(ifs, "normal", normal);
  set(ifs, "normalPerVertex", false);
  set(normal, "vector", std::vector<Vec3f>(2, Vec3f{0, 0, 1}));
  EXPECT_FALSE(build(ifs).refresh.has_value());
  NodePtr quad = face_set({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {0, 1, 2, 3});
  set(quad, "normal", make("Normal"));
  set(*quad->get_if<NodePtr>("normal"), "vector", std::vector<Vec3f>(4, Vec3f{0, 0, 1}));
  EXPECT_TRUE(build(quad).refresh.has_value());
  set(quad, "convex", false);
  EXPECT_FALSE(build(quad).refresh.has_value());
}

TEST_F(Geometry, BadIndicesSkipTheirFaceWithAWarning) {
  NodePtr ifs = face_set({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}, {0, 1, 2, -1, 0, 1, 9, -1, 0, -5, 2, -1, 0, 1});
  const GeometryResult result = build(ifs);
  EXPECT_EQ(triangle_count(result.mesh), 1u);
  ASSERT_EQ(result.warnings.size(), 3u);
  EXPECT_NE(result.warnings[0].find("coordIndex 9 is out of range"), std::string::npos) << result.warnings[0];
  EXPECT_NE(result.warnings[2].find("fewer than 3"), std::string::npos) << result.warnings[2];

  set(ifs, "color", colors({{1, 0, 0}}));
  set(ifs, "colorPerVertex", false);  // one colour for the first face, none for the others
  const GeometryResult colored = build(ifs);
  EXPECT_EQ(triangle_count(colored.mesh), 1u);
  EXPECT_EQ(colored.mesh.colors.size(), colored.mesh.positions.size());
}

TEST_F(Geometry, NonFiniteCoordinatesSkipTheFace) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  NodePtr ifs = face_set({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {nan, 0, 0}, {3e38f, -3e38f, 3e38f}},
                         {0, 1, 2, -1, 0, 3, 2, -1, 0, 4, 1, 2});
  set(ifs, "convex", false);
  set(ifs, "creaseAngle", 1.0f);
  const GeometryResult result = build(ifs);
  // Huge but finite coordinates are drawn (a sliver next to them may fall below precision).
  EXPECT_GE(triangle_count(result.mesh), 2u);
  ASSERT_EQ(result.warnings.size(), 1u);
  EXPECT_NE(result.warnings[0].find("face 1 has a coordinate that is not a finite number"), std::string::npos);
}

TEST_F(Geometry, LimitsAreCheckedBeforeAllocating) {
  GeometryOptions options;
  options.max_vertices = 100;
  const auto sphere = build_geometry(*make("Sphere"), options);
  ASSERT_FALSE(sphere.ok());
  EXPECT_EQ(sphere.error().code, Errc::LimitExceeded);

  NodePtr grid = make("ElevationGrid");
  set(grid, "xDimension", std::int32_t{1} << 30);
  set(grid, "zDimension", std::int32_t{1} << 30);
  const auto huge = build_geometry(*grid);
  ASSERT_FALSE(huge.ok());
  EXPECT_EQ(huge.error().code, Errc::LimitExceeded);

  NodePtr cube = face_set(kCubePoints, kCubeFaces);
  options.max_vertices = 20;
  EXPECT_EQ(build_geometry(*cube, options).error().code, Errc::LimitExceeded);
  options.max_vertices = 24;
  EXPECT_TRUE(build_geometry(*cube, options).ok());
}

TEST_F(Geometry, ElevationGridQuadsFaceUpWithPerQuadColors) {
  NodePtr grid = make("ElevationGrid");
  set(grid, "xDimension", std::int32_t{3});
  set(grid, "zDimension", std::int32_t{2});
  set(grid, "xSpacing", 0.5f);
  set(grid, "zSpacing", 2.0f);
  set(grid, "height", std::vector<float>{0, 0, 0, 0, 0, 0});
  set(grid, "color", colors({{1, 0, 0}, {0, 1, 0}}));
  set(grid, "colorPerVertex", false);
  Mesh mesh = build(grid).mesh;
  EXPECT_EQ(triangle_count(mesh), 4u);
  expect_winding_follows_normals(mesh);
  for (const glm::vec3& normal : mesh.normals) EXPECT_EQ(normal, glm::vec3(0, 1, 0));
  expect_near(mesh.bounds_max, {1, 0, 2});
  EXPECT_EQ(mesh.colors[mesh.indices[0]], glm::vec4(1, 0, 0, 1));
  EXPECT_EQ(mesh.colors[mesh.indices[6]], glm::vec4(0, 1, 0, 1));
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {1, 0, 2})], glm::vec2(1, 1));
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {0.5f, 0, 0})], glm::vec2(0.5f, 0));

  set(grid, "ccw", false);
  for (const glm::vec3& normal : build(grid).mesh.normals) EXPECT_EQ(normal, glm::vec3(0, -1, 0));
  set(grid, "height", std::vector<float>{0, 0});
  const GeometryResult short_heights = build(grid);
  EXPECT_TRUE(short_heights.mesh.empty());
  EXPECT_EQ(short_heights.warnings.size(), 1u);
}

TEST_F(Geometry, StraightExtrusionOfTheDefaultSquareIsABox) {
  const GeometryResult result = build(make("Extrusion"));
  const Mesh& mesh = result.mesh;
  EXPECT_EQ(triangle_count(mesh), 12u);  // four sides and two caps
  EXPECT_EQ(mesh.positions.size(), 24u);
  expect_near(mesh.bounds_min, {-1, 0, -1});
  expect_near(mesh.bounds_max, {1, 1, 1});
  expect_winding_follows_normals(mesh);
  for (std::size_t t = 0; t < triangle_count(mesh); ++t) {
    const glm::vec3 centroid = (corner(mesh, t, 0) + corner(mesh, t, 1) + corner(mesh, t, 2)) / 3.0f;
    EXPECT_GT(glm::dot(triangle_cross(mesh, t), centroid - glm::vec3(0, 0.5f, 0)), 0.0f) << "triangle " << t;
  }
  // Sides: s along the crossSection by length, t along the spine; the +X side runs s 0..0.25.
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {1, 1, -1}, {1, 0, 0})], glm::vec2(0.25f, 1));
  // Caps: the crossSection's box onto 0..1, S along X and T along Z.
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {1, 1, -1}, {0, 1, 0})], glm::vec2(1, 0));
}

TEST_F(Geometry, ExtrusionOfACircleWithCreaseAngleIsASmoothCylinder) {
  std::vector<Vec2f> circle;
  for (int k = 0; k <= 16; ++k) circle.push_back({std::cos(-k * 0.3926991f), std::sin(-k * 0.3926991f)});
  circle.back() = circle.front();
  NodePtr extrusion = make("Extrusion");
  set(extrusion, "crossSection", circle);
  set(extrusion, "spine", std::vector<Vec3f>{{0, -1, 0}, {0, 0, 0}, {0, 1, 0}});
  set(extrusion, "creaseAngle", 1.0f);
  set(extrusion, "beginCap", false);
  set(extrusion, "endCap", false);
  const Mesh mesh = build(extrusion).mesh;
  EXPECT_EQ(triangle_count(mesh), 2u * 16u * 2u);
  expect_winding_follows_normals(mesh);
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    expect_near(mesh.normals[v], glm::normalize(glm::vec3(mesh.positions[v].x, 0, mesh.positions[v].z)), 1e-4f);
  }
  // The seam keeps both s = 0 and s = 1.
  EXPECT_EQ(mesh.positions.size(), 17u * 3u);
}

TEST_F(Geometry, ExtrusionScpsForCollinearBentAndClosedSpines) {
  // A collinear spine along +X turns the crossSection's plane from +Y onto +X.
  NodePtr along_x = make("Extrusion");
  set(along_x, "spine", std::vector<Vec3f>{{0, 0, 0}, {2, 0, 0}, {3, 0, 0}});
  Mesh mesh = build(along_x).mesh;
  expect_near(mesh.bounds_min, {0, -1, -1});
  expect_near(mesh.bounds_max, {3, 1, 1});
  expect_winding_follows_normals(mesh);

  // A right-angle bend: the middle cross-section lies in the plane bisecting the corner.
  NodePtr bent = make("Extrusion");
  set(bent, "spine", std::vector<Vec3f>{{0, 0, 0}, {0, 2, 0}, {2, 2, 0}});
  set(bent, "scale", std::vector<Vec2f>{{0.5f, 0.5f}});
  mesh = build(bent).mesh;
  for (const glm::vec3& p : mesh.positions) {
    if (std::abs(p.x + p.y - 2.0f) < 1e-4f || p.y < 1e-4f || p.x > 2 - 1e-4f) continue;
    ADD_FAILURE() << "vertex off the three cross-sections: " << p.x << " " << p.y << " " << p.z;
  }
  EXPECT_EQ(mesh.indices.size() / 3, 2u * 4u * 2u + 4u);

  // A closed square loop: the last ring is the first, so the seam is smooth with creaseAngle.
  NodePtr loop = make("Extrusion");
  set(loop, "spine", std::vector<Vec3f>{{0, 0, 0}, {4, 0, 0}, {4, 0, 4}, {0, 0, 4}, {0, 0, 0}});
  set(loop, "scale", std::vector<Vec2f>{{0.5f, 0.5f}});
  set(loop, "beginCap", false);
  set(loop, "endCap", false);
  mesh = build(loop).mesh;
  EXPECT_EQ(triangle_count(mesh), 4u * 4u * 2u);
  for (const glm::vec3& p : mesh.positions) EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  // The corners' cross-sections lie in the bisecting planes, unscaled: half a diagonal out.
  const float out = 0.5f / std::sqrt(2.0f);
  expect_near(mesh.bounds_min, {-out, -0.5f, -out}, 1e-4f);
  expect_near(mesh.bounds_max, {4 + out, 0.5f, 4 + out}, 1e-4f);
}

TEST_F(Geometry, ExtrusionSurvivesDegenerateAndHugeInput) {
  NodePtr extrusion = make("Extrusion");
  set(extrusion, "spine", std::vector<Vec3f>{{0, 0, 0}, {0, 0, 0}, {3e38f, 3e38f, -3e38f}, {0, 0, 0}});
  set(extrusion, "scale", std::vector<Vec2f>{{3e38f, 3e38f}, {0, 0}});
  set(extrusion, "convex", false);
  set(extrusion, "creaseAngle", 3.0f);
  const auto result = build_geometry(*extrusion);
  EXPECT_TRUE(result.ok());
  set(extrusion, "spine", std::vector<Vec3f>{{0, 0, 0}, {0, 0, 0}});
  EXPECT_TRUE(build_geometry(*extrusion).ok());
}

TEST_F(Geometry, LinesAndPointsCarryTheirColors) {
  NodePtr lines = make("IndexedLineSet");
  set(lines, "coord", coordinate({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}));
  set(lines, "coordIndex", std::vector<std::int32_t>{0, 1, 2, -1, 2, 3, -1, 3, 7});
  set(lines, "color", colors({{1, 0, 0}, {0, 1, 0}}));
  set(lines, "colorPerVertex", false);
  const GeometryResult result = build(lines);
  const Mesh& mesh = result.mesh;
  EXPECT_EQ(mesh.primitive, Primitive::Lines);
  EXPECT_EQ(mesh.indices.size(), 2u * 3u);
  EXPECT_TRUE(mesh.normals.empty());
  EXPECT_EQ(mesh.colors[mesh.indices[0]], glm::vec4(1, 0, 0, 1));
  EXPECT_EQ(mesh.colors[mesh.indices[4]], glm::vec4(0, 1, 0, 1));
  EXPECT_EQ(mesh.positions.size(), 5u);  // point 2 ends one polyline in red and starts one in green
  EXPECT_EQ(result.warnings.size(), 1u);

  NodePtr points = make("PointSet");
  set(points, "coord", coordinate({{0, 0, 0}, {1, 2, 3}}));
  set(points, "color", colors({{1, 0, 0}, {0, 0, 1}}));
  const Mesh cloud = build(points).mesh;
  EXPECT_EQ(cloud.primitive, Primitive::Points);
  EXPECT_EQ(cloud.indices, (std::vector<std::uint32_t>{0, 1}));
  EXPECT_EQ(cloud.colors[1], glm::vec4(0, 0, 1, 1));
  expect_near(cloud.bounds_max, {1, 2, 3});

  NodePtr points_2d = make("PointSet2D");
  set(points_2d, "coord", coordinate_2d({{1, 2}}));
  EXPECT_EQ(build(points_2d).mesh.positions, (std::vector<glm::vec3>{{1, 2, 0}}));
  NodePtr lines_2d = make("IndexedLineSet2D");
  set(lines_2d, "coord", coordinate_2d({{0, 0}, {1, 0}}));
  set(lines_2d, "coordIndex", std::vector<std::int32_t>{0, 1});
  EXPECT_EQ(build(lines_2d).mesh.indices.size(), 2u);
}

TEST_F(Geometry, RectangleAndCircleAreFilledAndOutlined) {
  NodePtr rectangle = make("Rectangle");
  set(rectangle, "size", Vec2f{4, 2});
  Mesh mesh = build(rectangle).mesh;
  EXPECT_EQ(triangle_count(mesh), 2u);
  EXPECT_EQ(mesh.outline_indices.size(), 8u);
  EXPECT_FALSE(mesh.solid);
  EXPECT_TRUE(mesh.normals.empty());
  EXPECT_NEAR(total_area(mesh), 8.0, 1e-6);
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {2, 1, 0})], glm::vec2(1, 1));
  expect_near(mesh.bounds_min, {-2, -1, 0});

  NodePtr circle = make("Circle");
  set(circle, "radius", 2.0f);
  GeometryOptions options;
  options.circle_segments = 256;
  mesh = build(circle, options).mesh;
  EXPECT_EQ(triangle_count(mesh), 256u);
  EXPECT_EQ(mesh.outline_indices.size(), 512u);
  EXPECT_NEAR(total_area(mesh), 4 * 3.14159265, 0.01);
  for (std::size_t t = 0; t < triangle_count(mesh); ++t) EXPECT_GT(triangle_cross(mesh, t).z, 0.0f);
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {2, 0, 0})], glm::vec2(1, 0.5f));
}

TEST_F(Geometry, IndexedFaceSet2DFacesTurnUpAndAreOutlined) {
  NodePtr ifs = make("IndexedFaceSet2D");
  set(ifs, "coord", coordinate_2d({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}, {3, 0}, {4, 0}, {3, 4}}));
  set(ifs, "coordIndex", std::vector<std::int32_t>{5, 4, 3, 2, 1, 0, -1, 6, 7, 8});  // the L clockwise
  set(ifs, "convex", false);
  const Mesh mesh = build(ifs).mesh;
  EXPECT_NEAR(total_area(mesh), 3.0 + 2.0, 1e-5);
  for (std::size_t t = 0; t < triangle_count(mesh); ++t) EXPECT_GT(triangle_cross(mesh, t).z, 0.0f);
  EXPECT_EQ(mesh.outline_indices.size(), 2u * (6u + 3u));
  EXPECT_TRUE(mesh.normals.empty());
  // The bounding box (0..4 by 0..4) onto the unit square.
  EXPECT_EQ(mesh.texcoords[find_vertex(mesh, {2, 1, 0})], glm::vec2(0.5f, 0.25f));
}

TEST_F(Geometry, TwoDSetsWithoutCoordIndexTakeThePointsInOrder) {
  NodePtr face = make("IndexedFaceSet2D");
  set(face, "coord", coordinate_2d({{0, 0}, {2, 0}, {2, 2}, {0, 2}}));
  set(face, "color", colors({{0, 1, 0}, {1, 0, 0}}));
  set(face, "colorPerVertex", false);
  const Mesh filled = build(face).mesh;
  EXPECT_NEAR(total_area(filled), 4.0, 1e-6);
  EXPECT_EQ(filled.outline_indices.size(), 8u);
  EXPECT_EQ(filled.colors[0], glm::vec4(0, 1, 0, 1));  // the one face takes the first colour

  NodePtr lines = make("IndexedLineSet2D");
  set(lines, "coord", coordinate_2d({{0, 0}, {2, 0}, {2, 2}}));
  EXPECT_EQ(build(lines).mesh.indices, (std::vector<std::uint32_t>{0, 1, 1, 2}));
  NodePtr lines_3d = make("IndexedLineSet");  // VRML97 §6.24: no coordIndex, no lines
  set(lines_3d, "coord", coordinate({{0, 0, 0}, {1, 0, 0}}));
  EXPECT_TRUE(build(lines_3d).mesh.empty());
}

TEST_F(Geometry, Curve2DLinesCurvesAndEvenOddHoles) {
  NodePtr curve = make("Curve2D");
  // A 4x4 square, then (moveTo) a 2x2 square inside it: even-odd leaves a hole.
  set(curve, "point", coordinate_2d({{0, 0}, {4, 0}, {4, 4}, {0, 4}, {1, 1}, {3, 1}, {3, 3}, {1, 3}}));
  set(curve, "type", std::vector<std::int32_t>{1, 1, 1, 0, 1, 1, 1});
  GeometryResult result = build(curve);
  EXPECT_NEAR(total_area(result.mesh), 16.0 - 4.0, 1e-5);
  EXPECT_EQ(result.mesh.outline_indices.size(), 2u * 6u);
  EXPECT_EQ(result.mesh.texcoords.size(), result.mesh.positions.size());
  for (std::size_t t = 0; t < triangle_count(result.mesh); ++t) {
    const glm::vec3 c = (corner(result.mesh, t, 0) + corner(result.mesh, t, 1) + corner(result.mesh, t, 2)) / 3.0f;
    EXPECT_FALSE(c.x > 1 && c.x < 3 && c.y > 1 && c.y < 3) << "triangle " << t << " in the hole";
    EXPECT_GT(triangle_cross(result.mesh, t).z, 0.0f);
  }
  EXPECT_EQ(result.sources.size(), 2u);

  // A bow tie crosses itself: each half is filled.
  set(curve, "point", coordinate_2d({{0, 0}, {2, 2}, {2, 0}, {0, 2}}));
  set(curve, "type", std::vector<std::int32_t>{1, 1, 1});
  EXPECT_NEAR(total_area(build(curve).mesh), 2.0, 1e-5);

  // curveTo: the cubic from (0,0) with controls (0,1), (1,1) to (1,0), closed by its chord,
  // has area 3/5 (exactly, for this symmetric cubic: 3/20 · 4 = 0.6 of the unit box).
  set(curve, "point", coordinate_2d({{0, 0}, {0, 1}, {1, 1}, {1, 0}}));
  set(curve, "type", std::vector<std::int32_t>{2});
  set(curve, "fineness", 1.0f);
  GeometryOptions options;
  options.curve_segments = 64;
  EXPECT_NEAR(total_area(build(curve, options).mesh), 0.6, 1e-3);
  // With no types the points are one Bézier curve of their degree: the same cubic.
  set(curve, "type", std::vector<std::int32_t>{});
  EXPECT_NEAR(total_area(build(curve, options).mesh), 0.6, 1e-3);
  // nextCurveTo mirrors the last control point: an S of two arcs, each the same area.
  set(curve, "point", coordinate_2d({{0, 0}, {0, 1}, {1, 1}, {1, 0}, {2, -1}, {2, 0}}));
  set(curve, "type", std::vector<std::int32_t>{2, 3});
  EXPECT_NEAR(total_area(build(curve, options).mesh), 1.2, 1e-3);
}

TEST_F(Geometry, Curve2DWithTooFewPointsOrBadTypesWarns) {
  NodePtr curve = make("Curve2D");
  set(curve, "point", coordinate_2d({{0, 0}, {1, 0}, {1, 1}}));
  set(curve, "type", std::vector<std::int32_t>{1, 1, 2});
  GeometryResult result = build(curve);
  EXPECT_NEAR(total_area(result.mesh), 0.5, 1e-6);
  ASSERT_EQ(result.warnings.size(), 1u);
  set(curve, "type", std::vector<std::int32_t>{1, 7});
  result = build(curve);
  EXPECT_EQ(result.warnings.size(), 1u);
  EXPECT_TRUE(build(make("Curve2D")).mesh.empty());
}

TEST_F(Geometry, Curve2DWithHugeValuesTerminates) {
  std::vector<Vec2f> zigzag;
  for (int k = 0; k < 400; ++k) zigzag.push_back({(k % 2 ? 3e38f : -3e38f), float(k) * 1e35f});
  NodePtr curve = make("Curve2D");
  set(curve, "point", coordinate_2d(zigzag));
  set(curve, "type", std::vector<std::int32_t>(399, 1));
  const auto result = build_geometry(*curve);
  ASSERT_TRUE(result.ok()) << result.error().describe();
  EXPECT_FALSE(result->mesh.indices.empty());
  EXPECT_TRUE(result->warnings.empty());
  GeometryOptions options;
  options.max_work = 100;
  const auto limited = build_geometry(*curve, options);
  ASSERT_FALSE(limited.ok());
  EXPECT_EQ(limited.error().code, Errc::LimitExceeded);
}

}  // namespace
}  // namespace m4f::compositor
