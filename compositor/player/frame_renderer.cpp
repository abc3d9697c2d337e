#include "compositor/player/frame_renderer.hpp"

namespace m4f::compositor {

namespace {
constexpr std::uint32_t kDefaultWidth = 640;
constexpr std::uint32_t kDefaultHeight = 480;
}  // namespace

systems::Result<std::unique_ptr<FrameRenderer>> FrameRenderer::open(const std::string& path, FrameRendererOptions options) {
  std::unique_ptr<FrameRenderer> session(new FrameRenderer());
  M4F_TRY_ASSIGN(session->player_, Player::open(path, options.player));
  const auto scene_size = session->player_->scene_size();
  std::uint32_t width = options.width, height = options.height;
  if (width == 0 || height == 0) {
    width = scene_size ? scene_size->width : kDefaultWidth;
    height = scene_size ? scene_size->height : kDefaultHeight;
  }
  M4F_TRY_ASSIGN(session->context_, create_offscreen_context({options.backend, width, height}));
  M4F_TRY_ASSIGN(session->renderer_, Renderer::create(*session->context_, options.render));
  session->images_ = std::make_unique<ImageLoader>(path);
  return session;
}

systems::Result<Frame> FrameRenderer::render_at(double seconds) {
  M4F_TRY(player_->advance_to(seconds));
  SceneLayout layout;
  if (const auto size = player_->scene_size()) {
    layout.width = size->width;
    layout.height = size->height;
  }
  layout.pixel_metric = player_->pixel_metric();
  SceneServices services;
  services.images = images_.get();
  services.objects = &player_->objects();
  services.inline_scene = [this](const bifs::Node& node) { return player_->inline_scene(node); };
  M4F_TRY(renderer_->render(player_->graph(), layout, services));
  M4F_TRY_ASSIGN(const auto pixels, context_->read_rgba());
  return Frame{context_->width(), context_->height(), pixels, seconds};
}

std::vector<std::string> FrameRenderer::take_warnings() {
  std::vector<std::string> warnings = player_->take_warnings();
  for (auto& warning : renderer_->take_warnings()) warnings.push_back(std::move(warning));
  return warnings;
}

}  // namespace m4f::compositor
