// Tessellation of the geometry nodes into Meshes: VRML97 §6 (Box, Cone, Cylinder, ElevationGrid,
// Extrusion, IndexedFaceSet, IndexedLineSet, PointSet, Sphere) and 14496-1 §9 2-D geometry
// (Rectangle, Circle, Curve2D, IndexedFaceSet2D, IndexedLineSet2D, PointSet2D).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "bifs/scene/node.hpp"
#include "compositor/render/mesh.hpp"
#include "systems/core/result.hpp"

namespace m4f::compositor {

struct GeometryOptions {
  std::uint32_t circle_segments = 64;   // Circle, Cylinder, Cone around their axis
  std::uint32_t sphere_slices = 48;     // around the y axis
  std::uint32_t sphere_stacks = 24;     // pole to pole
  std::uint32_t curve_segments = 16;    // per Curve2D Bézier piece at fineness 0.5 (DECISIONS C4)
  std::uint64_t max_vertices = 16u << 20;  // LimitExceeded past it: a node must not exhaust memory
  // Steps of each costly stage of one node (ear-clipping point tests, creaseAngle neighbour
  // visits, Curve2D fill slabs), so that hostile input ends in bounded time. Past it faces are
  // fanned and normals left flat (with a warning), and a Curve2D fill is LimitExceeded.
  std::uint64_t max_work = 1u << 26;
};

// How a built IndexedFaceSet follows new values of its Coordinate and Normal without being
// tessellated again: each vertex copies one point and the normal of the same index, and its faces
// need no ear clipping. What else could change with the points is kept to be checked: each face's
// fate (drawn, or skipped as degenerate) and, with the default texture mapping, the corners that
// span it.
struct VertexRefresh {
  const bifs::Node* coord = nullptr;
  const bifs::Node* normal = nullptr;
  std::size_t point_count = 0, normal_count = 0;
  std::vector<std::uint32_t> point_of_vertex;
  std::vector<std::uint32_t> corner_points;  // every face read from coordIndex, one after another
  std::vector<std::uint32_t> face_ends;      // face f's corners end at face_ends[f]
  std::vector<std::uint8_t> face_states;     // what the build found for each face
  bool default_texcoords = false;
};

struct GeometryResult {
  Mesh mesh;
  // The nodes the mesh was built from (the geometry node, its Coordinate, Normal, Color,
  // TextureCoordinate…): a change to any of them means building it again.
  std::vector<const bifs::Node*> sources;
  // What was skipped and why (an index out of range, a degenerate face…), one line each, each
  // starting with the node type; past 64 lines, one last line counts the rest.
  std::vector<std::string> warnings;
  // Set for a 3-D IndexedFaceSet with a Normal whose corners each take the normal, colour and
  // texture coordinate of their point's index, and whose faces are convex or triangles.
  std::optional<VertexRefresh> refresh;
};

// Whether build_geometry knows this node type; a PROTO instance is the first node of its body
// (VRML97 §4.8.3), and `sources` then starts with the instance and that node.
bool is_tessellated_geometry(const bifs::Node& node);

// Unsupported for a node that is not one of the geometries above; LimitExceeded past
// options.max_vertices. Bad indices never fail the node: the faces or lines they touch are
// skipped and named in `warnings`.
systems::Result<GeometryResult> build_geometry(const bifs::Node& node, const GeometryOptions& options = {});

// Rewrites result.mesh's positions, normals, default texture coordinates and bounds from the
// current values of result.refresh's Coordinate and Normal, as build_geometry would make them
// after a change to those two nodes alone. False (and the mesh untouched) when it cannot be the
// same mesh: no refresh, other counts, or a face drawn before is now skipped or the reverse; the
// node is then built again.
bool refresh_vertices(GeometryResult& result);

}  // namespace m4f::compositor
