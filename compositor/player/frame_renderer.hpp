// A scene file played and drawn frame by frame: the Player's timeline, the Renderer and an
// offscreen context together, as `m4face render` and `snapshot` use them.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "compositor/backend/offscreen_context.hpp"
#include "compositor/output/frame_sink.hpp"
#include "compositor/player/player.hpp"
#include "compositor/render/image_loader.hpp"
#include "compositor/render/renderer.hpp"

namespace m4f::compositor {

struct FrameRendererOptions {
  // The frame size; 0 takes the scene's (BIFSConfig pixelWidth/pixelHeight), else 640x480.
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  Backend backend = Backend::OsMesa;
  RenderOptions render;
  PlayerOptions player;
};

class FrameRenderer {
 public:
  static systems::Result<std::unique_ptr<FrameRenderer>> open(const std::string& path, FrameRendererOptions options = {});

  // Plays the scene up to `seconds` (forward only, as the Player does) and draws it. The frame's
  // pixels stay valid until the next call.
  systems::Result<Frame> render_at(double seconds);

  Player& player() { return *player_; }
  Renderer& renderer() { return *renderer_; }
  std::uint32_t width() const { return context_->width(); }
  std::uint32_t height() const { return context_->height(); }
  // The player's and the renderer's warnings since the last call, each once.
  std::vector<std::string> take_warnings();

 private:
  FrameRenderer() = default;
  std::unique_ptr<Player> player_;
  std::unique_ptr<OffscreenContext> context_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<ImageLoader> images_;
};

}  // namespace m4f::compositor
