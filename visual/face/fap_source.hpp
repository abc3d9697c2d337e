// FAP frames with their times from any of the files that carry them: a .fap text file (frames in
// line order at the header's rate, fap-semantics.md §11), a raw FBA stream, or the FBA track of
// an MP4 file (frame times from the stream). The kind is told by content, as the readers do.
#pragma once
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "systems/core/result.hpp"
#include "visual/fap/fap_file.hpp"
#include "visual/fba/fba_reader.hpp"

namespace m4f::visual::face {

struct TimedFapFrame {
  FapFrame faps;
  double time = 0;  // seconds from the first frame
};

class FapSource {
 public:
  static systems::Result<FapSource> open_file(const std::string& path, std::optional<std::uint32_t> es_id = std::nullopt);

  // The next frame; false at the end.
  systems::Result<bool> next(TimedFapFrame& frame);
  double frame_rate() const;
  // The frame count a .fap header declares; nullopt for streams, whose length is not known ahead.
  std::optional<std::uint64_t> declared_frames() const;
  std::vector<systems::Warning> warnings() const;

 private:
  FapSource() = default;
  std::optional<FapFileReader> text_;
  std::optional<fba::FbaFileReader> stream_;
  std::uint64_t index_ = 0;
};

}  // namespace m4f::visual::face
