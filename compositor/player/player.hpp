// The timeline of the terminal (ISO/IEC 14496-1 §7.3 timing: access units are applied at their
// composition time; scene time is seconds since the scene started, 0 at the first BIFS AU). A
// Player reads an MP4 file AU by AU, applies the OD and BIFS command AUs due by a given time to
// an OD table and a scene graph, runs the scene's behaviour (BehaviorEngine) at that time, and
// resolves Inline nodes (VRML97 §6.25, 14496-1 §9.4.2 Inline) into scenes of their own. The
// file's FBA tracks are decoded in step and each frame, when due, is written into the FAP node
// of the Face the stream is bound to (face_links.hpp; ../shared/spec/face-nodes.md §3, §10).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bifs/scene/scene_graph.hpp"
#include "compositor/player/behaviors.hpp"
#include "compositor/player/face_links.hpp"
#include "compositor/player/fba_tracks.hpp"
#include "compositor/player/scene_faces.hpp"
#include "compositor/player/scene_streams.hpp"
#include "systems/core/limits.hpp"
#include "systems/core/parse_context.hpp"
#include "systems/demux/demuxer.hpp"
#include "systems/demux/od_table.hpp"

namespace m4f::compositor {

struct PlayerOptions {
  systems::Limits limits;
  systems::Strictness strictness = systems::Strictness::Normal;
  // Inline scenes nest at most this deep (a scene including itself is refused at any depth).
  unsigned max_inline_depth = 8;
  // `--link FACE=ES_ID`: binds FBA streams to Faces before the automatic rule (face_links.hpp).
  // They apply to this file's scene, not to Inline scenes.
  std::vector<FaceLinkOverride> face_links;
};

struct SceneSize {
  unsigned width = 0, height = 0;
};

class Player {
 public:
  // Opens the file and sets up its streams: the BIFS command streams of the IOD's scene (every
  // one when the IOD lists none) decode into graph(), the OD streams into objects(); then
  // advances to time 0.
  static systems::Result<std::unique_ptr<Player>> open(const std::string& path, PlayerOptions options = {});
  ~Player();
  Player(const Player&) = delete;
  Player& operator=(const Player&) = delete;

  // Applies every OD and BIFS AU whose composition time is <= `seconds`, in decoding order,
  // reading one AU ahead at most, then ticks the behaviour at `seconds` and advances the Inline
  // scenes in step. An earlier time than the last one restarts from the beginning (the same
  // graph object, emptied; its generation() changes). Errors name the file and the offset.
  systems::Result<void> advance_to(double seconds);

  bifs::SceneGraph& graph() { return graph_; }
  const bifs::SceneGraph& graph() const { return graph_; }
  const systems::demux::OdTable& objects() const { return objects_; }
  // The pixelWidth/pixelHeight of the first BIFS stream's BIFSConfig, when it has a size.
  std::optional<SceneSize> scene_size() const;
  bool pixel_metric() const;
  // The latest of the movie's duration (mvhd), the last AU's composition time over every stream read and the end of each
  // non-looping TimeSensor active at time 0 (startTime + cycleInterval, or an earlier stopTime
  // after startTime). Looping sensors and sensors started later do not count.
  double end_time() const { return end_time_; }
  const std::string& path() const { return path_; }
  double time() const { return time_; }
  // Engine, decoding (ParseContext) and Inline warnings since the last call; Inline scenes' own
  // warnings are included, prefixed with their file.
  std::vector<std::string> take_warnings();
  // OD and BIFS access units applied since the file was (re)opened.
  std::uint64_t access_units_applied() const { return applied_; }

  // The FBA streams of the file (those of the root scene's player; an Inline "od:N" scene of the
  // same file reads none) and the Faces they animate now, with the reason for each binding and
  // the warnings of the last resolution. Bindings are resolved again after each AU applied.
  // The first resolution once the scene has a root (at open, when the scene starts at time 0)
  // fails when an override names no Face or no FBA stream; later, such an override is warned
  // about and nothing is bound.
  const std::vector<std::uint32_t>& fba_streams() const { return fba_streams_; }
  const FaceLinks& face_links() const { return face_links_; }

  // The scene an Inline node shows, or nullptr while there is none (its url is empty, not
  // supported, names an OD not received yet, or would nest too deep or include itself). Its url
  // items are tried in order: "od:N" or an OD id naming a BIFS stream of this file (decoded into
  // a graph of its own), a local MP4 file relative to this file's folder (a nested Player), a
  // VRML/BT text file (.wrl, .bt, .x3dv: a nested Player without streams, whose scene is static
  // but whose behaviour runs), or a remote URL (Unsupported, warned once). The nested
  // scene's time starts when it is first asked for and then follows this player's. An Inline of
  // a nested scene is resolved by the player of that scene (relative to its file).
  bifs::SceneGraph* inline_scene(const bifs::Node& inline_node);

 private:
  struct Nested;
  // An MP4 file's streams, or a text scene file.
  enum class Source : std::uint8_t { Mp4, Text };
  Player(std::string path, PlayerOptions options, SceneStreamChoice choice, std::vector<std::string> ancestry,
         Source source);
  static systems::Result<std::unique_ptr<Player>> open_nested(const std::string& path, PlayerOptions options,
                                                              SceneStreamChoice choice, std::vector<std::string> ancestry,
                                                              Source source);
  systems::Result<void> start();
  Player* owner_of(const bifs::Node& inline_node);  // the player whose scene holds it, if any
  bifs::SceneGraph* own_inline_scene(const bifs::Node& inline_node);
  systems::Result<void> apply(const systems::demux::AccessUnit& unit);
  systems::Result<std::unique_ptr<Player>> resolve_inline(const bifs::Url& url, bool& retry_later);
  // Reads the text scene file path_ (bifs::read_text_scene_file) into graph_: it has no streams,
  // so it is complete at time 0.
  systems::Result<void> load_text_scene();
  void warn_once(const std::string& key, std::string message);
  // Resolves the Face bindings (after AUs were applied) and writes each bound stream's frame due
  // at `seconds` into its Face's FAP node when the frame or the binding is new.
  systems::Result<void> update_faces(double seconds);
  systems::Result<void> write_frame(const FaceLink& link, const visual::FapFrame& frame);

  std::string path_;
  PlayerOptions options_;
  SceneStreamChoice choice_;
  std::vector<std::string> ancestry_;  // the scenes including this one, then this one
  Source source_;
  systems::ParseContext context_;
  bifs::SceneGraph graph_;
  systems::demux::OdTable objects_;
  std::optional<systems::demux::Demuxer> demuxer_;
  SceneStreams streams_;
  std::unique_ptr<BehaviorEngine> engine_;
  bifs::Decoder* last_decoder_ = nullptr;  // the stream whose AU came last: Conditionals apply with it
  std::optional<systems::demux::AccessUnit> ahead_;  // read, not yet due
  bool at_end_ = false;
  std::map<std::uint32_t, std::uint32_t> au_numbers_;
  std::uint64_t applied_ = 0;
  double time_ = 0;
  bool started_ = false;
  double end_time_ = 0;
  std::map<const bifs::Node*, std::unique_ptr<Nested>> inlines_;
  std::vector<std::uint32_t> fba_streams_;
  std::map<std::uint32_t, FbaTrackCursor> fba_cursors_;  // by ES_ID, opened when first bound
  std::set<std::uint32_t> failed_fba_streams_;           // stopped after an error (warned)
  FaceLinks face_links_;
  std::optional<std::uint64_t> links_resolved_at_;  // applied_ when the links were resolved
  // What a Face's FAP node last received from a stream: a frame is written once, so that BIFS
  // commands may change the node between frames.
  struct Written {
    std::weak_ptr<const bifs::Node> face, fap;
    std::uint32_t es_id = 0;
    std::uint64_t frame = 0;
  };
  std::vector<Written> written_;
  // Every Face of the scene, animated from its FAP node into its renderedFace.
  SceneFaces faces_{visual::face::default_face_model()};
  std::vector<std::string> warnings_;
  std::set<std::string> warned_;
};

}  // namespace m4f::compositor
