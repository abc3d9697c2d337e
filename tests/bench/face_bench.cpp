// The face's cost per frame: FAP frame → deformed mesh (the interpretation alone, and with the
// animator's completion and high-level FAPs), the deformed mesh into renderedFace, renderedFace's
// IndexedFaceSets tessellated or refreshed, and the whole `face play` path drawn offscreen.
#include <benchmark/benchmark.h>

#include <cmath>

#include "compositor/player/face_stage.hpp"
#include "compositor/render/geometry.hpp"
#include "visual/face/default_model.hpp"
#include "visual/face/face_animator.hpp"
#include "visual/face/rendered_face.hpp"

namespace {

using namespace m4f;
using visual::face::FapValues;

std::size_t vertex_count(const visual::face::FaceModel& model) {
  std::size_t count = 0;
  for (const auto& mesh : model.meshes) count += mesh.positions.size();
  return count;
}

// A talking, glancing, nodding frame: every group of FAPs moves, as in the Xface files.
visual::FapFrame talking_frame(int k) {
  visual::FapFrame frame;
  const float phase = float(k) * 0.3f;
  for (int fap = visual::kFirstLowLevelFap; fap <= visual::kFapCount; ++fap) {
    const float amplitude = fap >= 48 && fap <= 50 ? 4000.0f : (fap >= 23 && fap <= 26 ? 3000.0f : 150.0f);
    frame.set_value(fap, std::int32_t(amplitude * std::sin(phase + float(fap))));
  }
  frame.set_value(3, std::int32_t(300 + 300 * std::sin(phase)));
  return frame;
}

void BM_DeformAllFaps(benchmark::State& state) {
  auto animator = visual::face::FaceAnimator::create(visual::face::default_face_model());
  if (!animator) {
    state.SkipWithError(animator.error().describe().c_str());
    return;
  }
  std::vector<FapValues> frames;
  for (int k = 0; k < 25; ++k) frames.push_back(animator->resolve(talking_frame(k)));
  std::size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(animator->animate(frames[k++ % frames.size()]).meshes.data());
  const auto vertices = double(vertex_count(visual::face::default_face_model()));
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["vertices/s"] = benchmark::Counter(double(state.iterations()) * vertices, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DeformAllFaps)->Unit(benchmark::kMillisecond);

void BM_AnimateFapFrame(benchmark::State& state) {
  auto animator = visual::face::FaceAnimator::create(visual::face::default_face_model());
  if (!animator) {
    state.SkipWithError(animator.error().describe().c_str());
    return;
  }
  std::vector<visual::FapFrame> frames;
  for (int k = 0; k < 25; ++k) {
    frames.push_back(talking_frame(k));
    frames.back().set_expression({1, 40, 0, 0, false, false});
    frames.back().set_viseme({std::uint8_t(1 + k % 14), 0, 63, false});
    frames.back().unset(4);  // leave some lip FAPs to the viseme
    frames.back().unset(51);
  }
  std::size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(animator->animate(frames[k++ % frames.size()]).meshes.data());
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_AnimateFapFrame)->Unit(benchmark::kMillisecond);

void BM_WriteRenderedFace(benchmark::State& state) {
  const auto& model = visual::face::default_face_model();
  auto animator = visual::face::FaceAnimator::create(model);
  bifs::SceneGraph graph;
  auto rendered = visual::face::RenderedFace::create(graph, model);
  auto face = graph.create_node("Face");
  if (!animator || !rendered || !face) {
    state.SkipWithError("cannot set up the face");
    return;
  }
  const auto& deformed = animator->animate(animator->resolve(talking_frame(3)));
  for (auto _ : state) {
    auto wrote = rendered->write(graph, **face, deformed);
    if (!wrote) state.SkipWithError(wrote.error().describe().c_str());
  }
}
BENCHMARK(BM_WriteRenderedFace)->Unit(benchmark::kMillisecond);

// renderedFace's IndexedFaceSets, holding a talking frame.
struct RenderedFaceGeometry {
  bifs::SceneGraph graph;
  std::vector<bifs::NodePtr> geometries;

  bool make() {
    const auto& model = visual::face::default_face_model();
    auto animator = visual::face::FaceAnimator::create(model);
    auto rendered = visual::face::RenderedFace::create(graph, model);
    auto face = graph.create_node("Face");
    if (!animator || !rendered || !face || !rendered->write(graph, **face, animator->animate(animator->resolve(talking_frame(3)))))
      return false;
    for (const bifs::NodePtr& shape : *rendered->root()->get_if<std::vector<bifs::NodePtr>>("children"))
      geometries.push_back(*shape->get_if<bifs::NodePtr>("geometry"));
    return true;
  }
};

// What the renderer did with each IndexedFaceSet of renderedFace whenever its points changed…
void BM_TessellateRenderedFace(benchmark::State& state) {
  RenderedFaceGeometry face;
  if (!face.make()) {
    state.SkipWithError("cannot set up the face");
    return;
  }
  const std::vector<bifs::NodePtr>& geometries = face.geometries;
  std::size_t triangles = 0;
  for (auto _ : state) {
    triangles = 0;
    for (const bifs::NodePtr& geometry : geometries) {
      auto built = compositor::build_geometry(*geometry);
      if (!built) {
        state.SkipWithError(built.error().describe().c_str());
        return;
      }
      triangles += built->mesh.indices.size() / 3;
    }
  }
  state.counters["triangles"] = double(triangles);
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TessellateRenderedFace)->Unit(benchmark::kMillisecond);

// … and what it does now from the second change on: the vertices rewritten from the new values.
void BM_RefreshRenderedFace(benchmark::State& state) {
  RenderedFaceGeometry face;
  if (!face.make()) {
    state.SkipWithError("cannot set up the face");
    return;
  }
  std::vector<compositor::GeometryResult> built;
  for (const bifs::NodePtr& geometry : face.geometries) {
    auto result = compositor::build_geometry(*geometry);
    if (!result || !result->refresh) {
      state.SkipWithError("a mesh of renderedFace cannot be refreshed");
      return;
    }
    built.push_back(std::move(*result));
  }
  for (auto _ : state) {
    for (compositor::GeometryResult& result : built) {
      if (!compositor::refresh_vertices(result)) state.SkipWithError("refresh_vertices refused");
    }
  }
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RefreshRenderedFace)->Unit(benchmark::kMillisecond);

void BM_FacePlayFrame(benchmark::State& state) {
  auto stage = compositor::FaceStage::create(visual::face::default_face_model(),
                                             {std::uint32_t(state.range(0)), std::uint32_t(state.range(1))});
  if (!stage) {
    state.SkipWithError(stage.error().describe().c_str());
    return;
  }
  int k = 0;
  for (auto _ : state) {
    auto frame = (*stage)->render(talking_frame(k++));
    if (!frame) state.SkipWithError(frame.error().describe().c_str());
    benchmark::DoNotOptimize(frame->rgba.data());
  }
  state.counters["frames/s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FacePlayFrame)->Args({640, 480})->Args({1280, 720})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
