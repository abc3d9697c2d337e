// MP4 files with a Face scene and FBA tracks, written with our own Mp4Writer for tests of the
// player, the renderer and the face animation: a BIFS track (ES 1) holding the scene given as
// BT/VRML text, an OD track (ES 2, when an FBA track has an OD) whose first AU declares those ODs, and the FBA
// tracks, each frame its own AU (decision F16) or several planes to an AU, at `frame_rate` Hz, coded losslessly so that the
// decoded values are those given.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "systems/core/result.hpp"
#include "visual/fap/fap_frame.hpp"

namespace m4f::test {

struct FbaTrackSpec {
  std::uint32_t es_id = 3;                  // = its track ID; 1 and 2 are the scene's
  std::optional<std::uint16_t> od_id = 10;  // the OD that lists it (none: not declared)
  unsigned frame_rate = 25;                 // frame i is due at (start_frame + i) / frame_rate s
  unsigned start_frame = 0;                 // a composition offset of this many frames on every AU
  unsigned frames_per_access_unit = 1;      // more: an AU holds that many planes, the later ones
                                            // timed by the stream's frame rate
  std::vector<visual::FapFrame> frames;
};

struct FaceMovieSpec {
  // The scene, in the text bifs::parse_text_scene reads (e.g. "DEF F Face { fap FAP {} }");
  // DEF names are kept (USENAMES).
  std::string scene;
  std::vector<FbaTrackSpec> fba_tracks;
};

systems::Result<void> write_face_movie(const std::filesystem::path& path, const FaceMovieSpec& spec);

// A frame with values that tell frames and streams apart: FAP 3 (open_jaw) = 10·index + seed,
// FAP 19 (close_t_l_eyelid) = −(index + seed), FAP 48 (head_pitch) = 3·index − seed; a viseme
// (select1 index % 15, select2 seed % 15, blend index % 64). The other FAPs are not set.
// Lossless coding keeps FAP 3 within ±1860: index and seed below about 180.
visual::FapFrame counting_frame(unsigned index, int seed = 0);

}  // namespace m4f::test
