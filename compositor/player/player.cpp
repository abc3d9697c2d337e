#include "compositor/player/player.hpp"

#include <algorithm>
#include <string_view>
#include <system_error>

#include <fmt/format.h>

#include "bifs/text/bt_parser.hpp"
#include "visual/face/default_model.hpp"
#include "visual/face/fap_node.hpp"

namespace m4f::compositor {

namespace sys = systems;

// The scene one Inline node shows, kept while its url stays the same.
struct Player::Nested {
  std::weak_ptr<const bifs::Node> node;
  std::vector<bifs::Url> url;
  std::unique_ptr<Player> player;  // NULL: the url gave nothing (warned)
  double started_at = 0;           // this player's time when the nested scene began
  bool failed = false;             // stopped advancing after an error (warned)
};

namespace {

constexpr std::uint8_t kSceneDescriptionStream = 0x03;

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return out;
}

bool is_remote(std::string_view url) {
  const auto colon = url.find("://");
  return colon != std::string_view::npos && colon > 1;  // "C:/…" is a drive letter, not a scheme
}

}  // namespace

Player::Player(std::string path, PlayerOptions options, SceneStreamChoice choice, std::vector<std::string> ancestry,
               Source source)
    : path_(std::move(path)), options_(options), choice_(choice), ancestry_(std::move(ancestry)), source_(source),
      context_(options.limits, options.strictness, path_), graph_(options.limits) {}

Player::~Player() = default;

sys::Result<std::unique_ptr<Player>> Player::open(const std::string& path, PlayerOptions options) {
  return open_nested(path, options, {SceneStreamChoice::Kind::Root, 0}, {}, Source::Mp4);
}

sys::Result<std::unique_ptr<Player>> Player::open_nested(const std::string& path, PlayerOptions options,
                                                         SceneStreamChoice choice, std::vector<std::string> ancestry,
                                                         Source source) {
  std::error_code ignored;
  const auto canonical = std::filesystem::weakly_canonical(path, ignored);
  ancestry.push_back(fmt::format("{}#{}", canonical.string(), choice.es_id));
  std::unique_ptr<Player> player(new Player(path, options, choice, std::move(ancestry), source));
  M4F_TRY(player->start());
  return player;
}

// (Re)opens the file: the demuxer, the decoders, a fresh behaviour engine and an empty graph
// (a text scene: the engine and the file's scene); then time 0.
sys::Result<void> Player::start() {
  engine_.reset();
  streams_ = {};
  last_decoder_ = nullptr;
  inlines_.clear();
  M4F_TRY(graph_.replace_scene({}));
  objects_ = {};
  ahead_.reset();
  at_end_ = false;
  au_numbers_.clear();
  applied_ = 0;
  time_ = 0;
  started_ = false;
  end_time_ = 0;
  fba_streams_.clear();
  fba_cursors_.clear();
  failed_fba_streams_.clear();
  face_links_ = {};
  links_resolved_at_.reset();
  written_.clear();
  if (source_ == Source::Text) {
    demuxer_.reset();
    at_end_ = true;
    engine_ = std::make_unique<BehaviorEngine>(graph_);
    M4F_TRY(load_text_scene());
    M4F_TRY(advance_to(0));
    for (const bifs::NodePtr& sensor : engine_->active_time_sensors())
      if (const auto end = time_sensor_end(*sensor)) end_time_ = std::max(end_time_, *end);
    return {};
  }

  auto demuxer = sys::demux::Demuxer::open_file(path_, options_.limits, options_.strictness);
  if (!demuxer) return demuxer.error();
  demuxer_.emplace(std::move(*demuxer));
  auto streams = open_scene_streams(*demuxer_, graph_, context_, choice_);
  if (!streams) return streams.error();
  streams_ = std::move(*streams);
  if (streams_.decoders.empty()) return sys::make_error(sys::Errc::Unsupported, fmt::format("{}: no BIFS command stream", path_));
  for (const std::uint32_t es_id : streams_.animation_streams)
    warn_once(fmt::format("anim {}", es_id), fmt::format("{}: ES {} is a BIFS-Anim stream, which is not decoded", path_, es_id));
  demuxer_->select(streams_.selected);
  // The FBA tracks are read by the player of the file's scene; an "od:N" scene of the same file
  // leaves them to it.
  if (choice_.kind != SceneStreamChoice::Kind::One) fba_streams_ = find_fba_streams(*demuxer_);

  engine_ = std::make_unique<BehaviorEngine>(graph_);
  engine_->set_command_buffer_applier([this](const bifs::Node&, std::span<const std::uint8_t> buffer) -> sys::Result<void> {
    bifs::Decoder* decoder = last_decoder_ != nullptr ? last_decoder_ : streams_.decoders.begin()->second.get();
    return decoder->apply_command_buffer(buffer);
  });

  // The last composition time over the streams read (the demuxer's last DTS plus that sample's
  // composition offset).
  for (const std::uint32_t es_id : streams_.selected) {
    const auto* stream = demuxer_->stream_by_es_id(es_id);
    const auto last_dts = demuxer_->last_dts(es_id);
    if (stream == nullptr || !last_dts) continue;
    const sys::mp4::Track& track = demuxer_->movie().tracks[stream->track_index];
    if (track.timescale == 0) continue;
    sys::mp4::SampleCursor cursor(track);
    cursor.seek(track.samples.sample_count - 1);
    const sys::mp4::SampleInfo last = cursor.peek();
    end_time_ = std::max(end_time_, double(*last_dts + (last.cts - last.dts)) / track.timescale);
  }
  // The presentation lasts as long as the file says (mvhd), which covers the media streams the
  // player does not read (an FBA or a video track).
  const sys::mp4::MovieHeader& header = demuxer_->movie().header;
  if (header.timescale != 0) end_time_ = std::max(end_time_, double(header.duration) / header.timescale);
  M4F_TRY(advance_to(0));
  for (const bifs::NodePtr& sensor : engine_->active_time_sensors())
    if (const auto end = time_sensor_end(*sensor)) end_time_ = std::max(end_time_, *end);
  return {};
}

sys::Result<void> Player::apply(const sys::demux::AccessUnit& unit) {
  ++applied_;
  const auto decoder = streams_.decoders.find(unit.es_id);
  if (decoder == streams_.decoders.end()) {
    auto applied = apply_od_access_unit(*demuxer_, unit, context_, objects_);
    if (!applied) return applied.error();
    return {};
  }
  last_decoder_ = decoder->second.get();
  decoder->second->set_time_offset(unit.cts_seconds());
  return decoder->second->decode_access_unit(unit.bytes, ++au_numbers_[unit.es_id], unit.file_offset * 8);
}

sys::Result<void> Player::advance_to(double seconds) {
  if (started_ && seconds < time_) M4F_TRY(start());
  started_ = true;
  while (!at_end_) {
    if (!ahead_) {
      sys::demux::AccessUnit unit;
      auto more = demuxer_->next(unit);
      if (!more) return more.error();
      if (!*more) {
        at_end_ = true;
        break;
      }
      ahead_ = std::move(unit);
    }
    if (ahead_->cts_seconds() > seconds) break;
    const sys::demux::AccessUnit unit = std::move(*ahead_);
    ahead_.reset();
    M4F_TRY(apply(unit));
  }
  M4F_TRY(update_faces(seconds));
  engine_->tick(seconds);
  // After the routes, which may set FAP fields too.
  M4F_TRY(faces_.update(graph_));
  time_ = seconds;
  for (auto entry = inlines_.begin(); entry != inlines_.end();) {
    Nested& nested = *entry->second;
    if (nested.node.expired()) {
      entry = inlines_.erase(entry);
      continue;
    }
    if (nested.player && !nested.failed) {
      auto advanced = nested.player->advance_to(seconds - nested.started_at);
      if (!advanced) {
        nested.failed = true;
        warnings_.push_back(fmt::format("Inline scene stopped: {}", advanced.error().describe()));
      }
    }
    ++entry;
  }
  return {};
}

sys::Result<void> Player::update_faces(double seconds) {
  // Nothing to bind before the scene arrives (its first BIFS AU may come after time 0).
  if (fba_streams_.empty() || !graph_.root()) return {};
  if (links_resolved_at_ != applied_) {
    const bool first = !links_resolved_at_.has_value();
    links_resolved_at_ = applied_;
    auto links = resolve_face_links(graph_, objects_, fba_streams_, options_.face_links);
    if (!links) {
      if (first) return std::move(links).error();
      face_links_ = {};
      warn_once("links " + links.error().message, fmt::format("{}: {}; no Face is animated", path_, links.error().describe()));
      return {};
    }
    face_links_ = std::move(*links);
    for (const std::string& warning : face_links_.warnings) warn_once("link " + warning, fmt::format("{}: {}", path_, warning));
  }
  for (const FaceLink& link : face_links_.links) {
    if (failed_fba_streams_.count(link.es_id) != 0) continue;
    auto cursor = fba_cursors_.find(link.es_id);
    if (cursor == fba_cursors_.end()) {
      auto opened = FbaTrackCursor::open(path_, link.es_id, options_.limits, options_.strictness);
      if (!opened) {
        failed_fba_streams_.insert(link.es_id);
        warnings_.push_back(fmt::format("FBA stream ES {} not read: {}", link.es_id, opened.error().describe()));
        continue;
      }
      cursor = fba_cursors_.emplace(link.es_id, std::move(*opened)).first;
    }
    auto frame = cursor->second.frame_at(seconds);
    for (std::string& warning : cursor->second.take_warnings()) warnings_.push_back(fmt::format("{}: {}", path_, warning));
    if (!frame) {
      failed_fba_streams_.insert(link.es_id);
      warnings_.push_back(fmt::format("FBA stream ES {} stopped: {}", link.es_id, frame.error().describe()));
      continue;
    }
    if (*frame != nullptr) M4F_TRY(write_frame(link, (*frame)->faps));
  }
  return {};
}

// Writes `frame` into the FAP node of the link's Face (made when the Face has none) unless that
// node already received it from this stream.
sys::Result<void> Player::write_frame(const FaceLink& link, const visual::FapFrame& frame) {
  const auto fap_field = link.face->field_index("fap");
  if (!fap_field) return {};
  bifs::NodePtr fap = link.face->get<bifs::NodePtr>(*fap_field);
  if (fap && (fap->is_proto_instance() || fap->type_name() != "FAP")) {
    warn_once(fmt::format("fap node {}", link.es_id),
              fmt::format("{}: Face {} holds a {} node as its FAP: ES {} is not shown", path_, describe_face(*link.face),
                          fap->type_name(), link.es_id));
    return {};
  }
  std::erase_if(written_, [](const Written& w) { return w.face.expired(); });  // Faces a command removed
  auto entry = std::find_if(written_.begin(), written_.end(), [&](const Written& w) { return w.face.lock() == link.face; });
  if (entry != written_.end() && fap && entry->fap.lock() == fap && entry->es_id == link.es_id && entry->frame == frame.number)
    return {};
  if (!fap) {
    M4F_TRY_ASSIGN(fap, graph_.create_node("FAP"));
    M4F_TRY(graph_.set_field(*link.face, *fap_field, fap));
  }
  M4F_TRY(visual::face::write_fap_node(graph_, *fap, frame));
  if (entry == written_.end()) entry = written_.insert(written_.end(), Written{});
  *entry = Written{link.face, fap, link.es_id, frame.number};
  return {};
}

std::optional<SceneSize> Player::scene_size() const {
  if (!streams_.first_config || !streams_.first_config->has_size) return std::nullopt;
  return SceneSize{streams_.first_config->pixel_width, streams_.first_config->pixel_height};
}

bool Player::pixel_metric() const { return streams_.first_config && streams_.first_config->pixel_metric; }

void Player::warn_once(const std::string& key, std::string message) {
  if (warned_.insert(key).second) warnings_.push_back(std::move(message));
}

std::vector<std::string> Player::take_warnings() {
  std::vector<std::string> out = std::exchange(warnings_, {});
  for (std::string& warning : faces_.take_warnings()) out.push_back(fmt::format("{}: {}", path_, warning));
  if (engine_)
    for (std::string& warning : engine_->take_warnings()) out.push_back(fmt::format("{}: {}", path_, warning));
  for (const sys::Warning& warning : context_.take_warnings()) out.push_back(fmt::format("{}: {}", path_, warning.describe()));
  for (auto& [node, nested] : inlines_)
    if (nested->player)
      for (std::string& warning : nested->player->take_warnings()) out.push_back(std::move(warning));
  return out;
}

Player* Player::owner_of(const bifs::Node& inline_node) {
  if (engine_->holds_inline(inline_node)) return this;
  for (auto& [node, nested] : inlines_)
    if (nested->player)
      if (Player* owner = nested->player->owner_of(inline_node)) return owner;
  return nullptr;
}

bifs::SceneGraph* Player::inline_scene(const bifs::Node& inline_node) {
  Player* owner = owner_of(inline_node);
  return (owner != nullptr ? owner : this)->own_inline_scene(inline_node);
}

bifs::SceneGraph* Player::own_inline_scene(const bifs::Node& inline_node) {
  const auto* url = inline_node.get_if<std::vector<bifs::Url>>("url");
  if (url == nullptr || url->empty()) return nullptr;
  auto found = inlines_.find(&inline_node);
  if (found != inlines_.end() && (found->second->node.expired() || found->second->url != *url)) {
    inlines_.erase(found);
    found = inlines_.end();
  }
  if (found != inlines_.end()) return found->second->player ? &found->second->player->graph() : nullptr;

  auto nested = std::make_unique<Nested>();
  nested->node = inline_node.weak_from_this();
  nested->url = *url;
  nested->started_at = time_;
  for (const bifs::Url& item : *url) {
    bool retry_later = false;
    auto resolved = resolve_inline(item, retry_later);
    if (retry_later) return nullptr;
    if (resolved) {
      nested->player = std::move(*resolved);
      break;
    }
    warn_once(fmt::format("inline {}", item.is_od ? fmt::format("od:{}", item.od_id) : item.url),
              fmt::format("Inline url not loaded: {}", resolved.error().describe()));
  }
  bifs::SceneGraph* scene = nested->player ? &nested->player->graph() : nullptr;
  inlines_[&inline_node] = std::move(nested);
  return scene;
}

sys::Result<std::unique_ptr<Player>> Player::resolve_inline(const bifs::Url& url, bool& retry_later) {
  const auto nest = [&](const std::string& path, SceneStreamChoice choice,
                        Source source) -> sys::Result<std::unique_ptr<Player>> {
    if (ancestry_.size() > options_.max_inline_depth) {
      return sys::make_error(sys::Errc::LimitExceeded,
                             fmt::format("{}: Inline scenes nested deeper than {}", path, options_.max_inline_depth));
    }
    std::error_code ignored;
    const std::string key = fmt::format("{}#{}", std::filesystem::weakly_canonical(path, ignored).string(), choice.es_id);
    if (std::find(ancestry_.begin(), ancestry_.end(), key) != ancestry_.end())
      return sys::make_error(sys::Errc::Invalid, fmt::format("{}: an Inline scene that includes itself", path));
    PlayerOptions nested = options_;
    nested.face_links.clear();  // they name this file's Faces and streams
    return open_nested(path, nested, choice, ancestry_, source);
  };

  if (const auto od_id = object_descriptor_id(url)) {
    if (source_ == Source::Text)
      return sys::make_error(sys::Errc::Unsupported, fmt::format("{}: a text scene has no OD {}", path_, *od_id));
    const sys::od::ObjectDescriptor* od = objects_.find(*od_id);
    if (od == nullptr) {
      retry_later = true;  // the OD may come in a later AU
      return sys::make_error(sys::Errc::Invalid, fmt::format("OD {} is not known yet", *od_id));
    }
    if (od->url) return resolve_inline(bifs::Url{false, 0, *od->url}, retry_later);
    for (const std::uint16_t es_id : objects_.stream_ids(*od_id)) {
      const auto* stream = demuxer_->stream_by_es_id(es_id);
      if (stream != nullptr && stream->esd.decoder_config.stream_type == kSceneDescriptionStream)
        return nest(path_, {SceneStreamChoice::Kind::One, es_id}, Source::Mp4);
    }
    return sys::make_error(sys::Errc::Unsupported, fmt::format("OD {} names no BIFS stream of {}", *od_id, path_));
  }
  if (is_remote(url.url))
    return sys::make_error(sys::Errc::Unsupported, fmt::format("remote Inline url '{}' is not fetched", url.url));
  std::string_view local = url.url;
  if (lower(local.substr(0, 7)) == "file://") local.remove_prefix(7);
  // "file.mp4#segment" names a segment of the file (14496-1 segment descriptors): not supported,
  // the whole scene is shown.
  if (const auto hash = local.find('#'); hash != std::string_view::npos) {
    warn_once(fmt::format("segment {}", url.url),
              fmt::format("Inline url '{}': the segment is ignored, the scene plays from its start", url.url));
    local = local.substr(0, hash);
  }
  const std::filesystem::path file = std::filesystem::path(path_).parent_path() / std::filesystem::path(local);
  const std::string extension = lower(file.extension().string());
  const bool text = extension == ".wrl" || extension == ".bt" || extension == ".x3dv";
  return nest(file.string(), {SceneStreamChoice::Kind::Root, 0}, text ? Source::Text : Source::Mp4);
}

sys::Result<void> Player::load_text_scene() {
  auto content = bifs::read_text_scene_file(path_, graph_);
  if (!content) return content.error();
  return graph_.replace_scene(std::move(*content));
}

}  // namespace m4f::compositor
