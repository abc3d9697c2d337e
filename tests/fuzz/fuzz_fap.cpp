// The .fap reader on arbitrary text, frame by frame. Whatever it reads must write back and read
// back to the same frames (decision F13): a difference is a finding, as a crash is. The first
// frames then go through the FBA encoder and decoder (evaluate_coding) with clamping, at a
// fap_quant, symmetry and coding rate taken from the input: our own stream failing to decode is
// a finding too.
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "visual/fap/fap_file.hpp"
#include "visual/fba/fap_evaluation.hpp"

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
  if (sequence->frames.empty()) return 0;
  visual::fba::EvaluationOptions coding;
  coding.encoder.source_frame_rate = 25;
  coding.encoder.fap_quant = unsigned(size % 32);
  coding.encoder.left_right_symmetry = (size & 32) != 0;
  coding.encoder.intra_period = 1 + unsigned(size % 7);
  if ((size & 64) != 0) coding.encoder.coding_frame_rate = 25.0 / (1 + double(size % 3));
  coding.encoder.clamp = true;
  constexpr std::size_t kCodedFrames = 64;
  std::size_t next = 0;
  const auto source = [&](visual::FapFrame& frame) -> systems::Result<bool> {
    if (next == std::min(kCodedFrames, sequence->frames.size())) return false;
    frame = sequence->frames[next++];
    return true;
  };
  if (!visual::fba::evaluate_coding(source, coding)) std::abort();
  return 0;
}
