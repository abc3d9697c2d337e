// The animated face as a glTF 2.0 binary (.glb) for Blender, three.js and other glTF tools: the
// model's meshes with their materials, texture and texture coordinates; the head's turn about
// 7.1 as a rotation channel of a pivot node; and everything else the FAPs do as one morph target
// per frame (sparse: only the vertices that moved), played by a LINEAR weights channel, so the
// file reproduces each frame exactly and blends between frames. The binary chunk is written to a
// temporary file as frames come, so memory holds one frame whatever the sequence's length.
#pragma once
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "systems/core/result.hpp"
#include "visual/face/face_animator.hpp"
#include "visual/face/fap_source.hpp"

namespace m4f::visual::face {

struct FaceExportSummary {
  std::uint64_t frames = 0;
  std::uint64_t bytes = 0;          // of the .glb
  std::uint64_t moved_vertices = 0;  // summed over frames and meshes: the morph targets' entries
};

class FaceAnimationWriter {
 public:
  // At most this many frames: a LINEAR weights channel indexes frames × frames weights.
  static constexpr std::uint64_t kMaxFrames = 65535;

  static systems::Result<std::unique_ptr<FaceAnimationWriter>> create(const FaceModel& model, const FapuValues& fapu,
                                                                     std::filesystem::path path);
  ~FaceAnimationWriter();
  FaceAnimationWriter(const FaceAnimationWriter&) = delete;
  FaceAnimationWriter& operator=(const FaceAnimationWriter&) = delete;

  // One frame at `time` seconds (later than the last): `values` are the resolved FAPs `face` was
  // deformed with (the head's turn is taken from them).
  systems::Result<void> add(double time, const FapValues& values, const DeformedFace& face);
  // Writes the .glb and removes the temporary file.
  systems::Result<FaceExportSummary> finish();

 private:
  struct State;
  explicit FaceAnimationWriter(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// Animates `model` with every frame of `source` and writes the result to `path`.
systems::Result<FaceExportSummary> export_face_animation(const FaceModel& model, FapSource& source,
                                                         const std::filesystem::path& path);

}  // namespace m4f::visual::face
