// The scene renderer: traverses a BIFS scene graph and draws it into an OffscreenContext
// (VRML97 §4.4 scene graph, §4.14 lighting model, §6 node semantics; ISO/IEC 14496-1 §9 2-D nodes,
// layers and pixel metrics). The compositor/player decides what the graph holds at a time; the
// renderer only draws it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bifs/scene/scene_graph.hpp"
#include "compositor/backend/offscreen_context.hpp"
#include "compositor/render/geometry.hpp"
#include "compositor/render/image_loader.hpp"
#include "systems/demux/od_table.hpp"

namespace m4f::compositor {

// The scene's own size and units (BIFSConfig pixelWidth/pixelHeight and pixelMetric, bifs.md §2).
// A zero size takes the frame's. The scene is scaled to fit the frame, centred, keeping its aspect.
struct SceneLayout {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  bool pixel_metric = false;
};

// What the renderer asks of the terminal while drawing; each may be empty.
struct SceneServices {
  ImageLoader* images = nullptr;                       // no loader: textures from URLs are not drawn
  const systems::demux::OdTable* objects = nullptr;    // for "od:N" texture URLs
  std::function<bifs::SceneGraph*(const bifs::Node&)> inline_scene;  // the graph an Inline shows
};

struct RenderOptions {
  GeometryOptions geometry;
};

struct RenderStats {
  std::uint64_t shapes = 0;      // drawn in the last frame
  std::uint64_t triangles = 0;
  std::uint64_t meshes_built = 0;  // since the renderer was made
  std::uint64_t meshes_refreshed = 0;  // vertices rewritten in place (refresh_vertices), since then
  std::uint64_t textures_loaded = 0;
};

class Renderer {
 public:
  // Unsupported when the context has no GL (the null backend) or the shaders do not build.
  static systems::Result<std::unique_ptr<Renderer>> create(OffscreenContext& context, RenderOptions options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Draws the graph into the context's frame (read it with context.read_rgba()). Meshes and
  // textures are kept between frames and rebuilt when a field they come from changes, which the
  // renderer learns by observing the graph (and the graphs of Inlines). Fails only on a GL error
  // or a scene deeper than the graph's Limits; what cannot be drawn is a warning.
  systems::Result<void> render(bifs::SceneGraph& graph, const SceneLayout& layout, const SceneServices& services = {});

  // Warnings since the last call, each said once per renderer ("Text is not drawn…").
  std::vector<std::string> take_warnings();
  const RenderStats& stats() const;

 private:
  struct Impl;
  explicit Renderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace m4f::compositor
