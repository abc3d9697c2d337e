// The bundled sample: an MP4 made with our own writer, for `make demo` and for tests that must run
// without the corpus.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "systems/core/result.hpp"

namespace m4f::sample {

// The BIFS SceneReplace of Group { children [ Face { fap FAP { open_jaw 100 } } ] } with
// BIFSConfig 08 20, from ../shared/spec/data/bifs/worked_example_bits.txt [medium].
extern const std::vector<std::uint8_t> kFaceSceneAccessUnit;
extern const std::vector<std::uint8_t> kFaceSceneBifsConfig;

struct SampleFileOptions {
  unsigned extra_samples = 0;   // OD-track padding samples after the first, one per second
  bool with_visual_track = true;  // a third track (mp4v, OTI 0x20) referenced by the OD
  unsigned visual_samples = 50;  // FBA planes of a talking face, at 25 Hz
};

// Writes an MP4 with an IOD, a BIFS track (ES 1), an OD track (ES 2) whose first AU is an
// ObjectDescriptorUpdate of OD 10 (ES_ID_Ref 1 -> track 3) and, optionally, a visual track 3.
systems::Result<void> write_sample_file(const std::string& path, const SampleFileOptions& options = {});

}  // namespace m4f::sample
