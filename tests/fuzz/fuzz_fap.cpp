// The .fap reader on arbitrary text, frame by frame. Whatever it reads must write back and read
// back to the same frames (decision F13): a difference is a finding, as a crash is.
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "visual/fap/fap_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace m4f;
  visual::FapReadOptions options;
  options.limits.max_frames = 10000;
  auto sequence = visual::read_fap(systems::memory_source(std::vector<std::uint8_t>(data, data + size), "fuzz.fap"), options);
  if (!sequence) return 0;
  auto text = visual::format_fap(*sequence);
  if (!text) std::abort();
  auto back = visual::read_fap(systems::memory_source(std::vector<std::uint8_t>(text->begin(), text->end()), "back.fap"), options);
  if (!back || back->frames != sequence->frames || back->header.name != sequence->header.name ||
      back->header.frame_rate != sequence->header.frame_rate || back->header.version != sequence->header.version) {
    std::abort();
  }
  return 0;
}
