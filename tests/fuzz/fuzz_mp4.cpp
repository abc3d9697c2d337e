// The MP4 box reader and everything behind it: open, report (OD AUs decoded), every AU read.
#include <cstdint>
#include <vector>

#include "systems/demux/demuxer.hpp"
#include "systems/demux/report.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace m4f::systems;
  Limits limits;
  limits.max_header_bytes = 1 << 20;
  limits.max_access_unit_bytes = 1 << 20;
  for (auto strictness : {Strictness::Normal, Strictness::Strict}) {
    auto reader = mp4::Mp4Reader::open(memory_source(std::vector<std::uint8_t>(data, data + size), "fuzz.mp4"), limits, strictness);
    if (!reader) continue;
    auto demuxer = demux::Demuxer::open(std::move(*reader));
    if (!demuxer) continue;
    ParseContext context(limits, strictness, "fuzz.mp4");
    (void)demux::build_report(*demuxer, context);
    demux::AccessUnit unit;
    for (int i = 0; i < 10000; ++i) {
      auto more = demuxer->next(unit);
      if (!more || !*more) break;
    }
    demuxer->seek(1.0);
    (void)demuxer->next(unit);
  }
  return 0;
}
