// Demultiplexing throughput on an hour-long MP4 made here: a 25 Hz visual stream, a 10 Hz
// "audio" stream and one OD AU, about 126k samples. Reports MB/s, AUs/s and peak RSS.
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "systems/demux/demuxer.hpp"
#include "systems/demux/report.hpp"
#include "systems/mp4/mp4_writer.hpp"
#include "systems/od/commands.hpp"

namespace {

namespace sys = m4f::systems;

constexpr unsigned kSeconds = 3600;

const std::string& hour_long_file() {
  static const std::string path = [] {
    const char* wanted = std::getenv("M4FACE_BENCH_FILE");  // keep the file for whole-command timings
    const std::string file = wanted != nullptr ? std::string(wanted)
                                               : (std::filesystem::temp_directory_path() /
                                                  ("m4face-bench-" + std::to_string(::getpid()) + ".mp4")).string();
    auto writer = sys::mp4::Mp4Writer::create(file);
    if (!writer) std::abort();
    sys::mp4::TrackConfig visual;
    visual.track_id = 1;
    visual.timescale = 25;
    visual.esd.decoder_config.stream_type = 4;
    visual.esd.decoder_config.object_type_indication = 0x20;
    sys::mp4::TrackConfig audio;
    audio.track_id = 2;
    audio.timescale = 1000;
    audio.esd.decoder_config.stream_type = 5;
    audio.esd.decoder_config.object_type_indication = 0x40;
    sys::mp4::TrackConfig objects;
    objects.track_id = 3;
    objects.in_root_od = true;
    objects.esd.decoder_config.stream_type = 1;
    objects.esd.decoder_config.object_type_indication = 1;
    objects.references.push_back({sys::fourcc("mpod"), {1, 2}});
    const auto v = writer->add_track(visual);
    const auto a = writer->add_track(audio);
    const auto o = writer->add_track(objects);
    sys::od::ObjectDescriptor od;
    od.tag = sys::od::kMp4OdTag;
    od.od_id = 10;
    od.es_id_refs = {1, 2};
    const std::vector<sys::od::Command> update = {sys::od::ObjectDescriptorUpdate{{od}}};
    if (!writer->write_sample(o, sys::od::encode_od_commands(update), 1000, true)) std::abort();
    std::mt19937 random(7);
    std::vector<std::uint8_t> payload(2048, 0x5A);
    for (unsigned tenth = 0; tenth < kSeconds * 10; ++tenth) {
      if (!writer->write_sample(a, std::span(payload).first(200 + random() % 400), 100, true)) std::abort();
      const unsigned first = tenth * 25 / 10, last = (tenth + 1) * 25 / 10;
      for (unsigned frame = first; frame < last; ++frame) {
        if (!writer->write_sample(v, std::span(payload).first(64 + random() % 700), 1, frame % 250 == 0)) std::abort();
      }
    }
    if (!writer->finish()) std::abort();
    return file;
  }();
  return path;
}

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;
}

void BM_OpenHourLongFile(benchmark::State& state) {
  const std::string& path = hour_long_file();
  for (auto _ : state) {
    auto demuxer = sys::demux::Demuxer::open_file(path);
    if (!demuxer) state.SkipWithError(demuxer.error().describe().c_str());
    benchmark::DoNotOptimize(demuxer);
  }
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}
BENCHMARK(BM_OpenHourLongFile)->Unit(benchmark::kMillisecond);

void BM_DemuxHourLongFile(benchmark::State& state) {
  const std::string& path = hour_long_file();
  std::uint64_t units = 0, bytes = 0;
  for (auto _ : state) {
    auto demuxer = sys::demux::Demuxer::open_file(path);
    if (!demuxer) {
      state.SkipWithError(demuxer.error().describe().c_str());
      break;
    }
    sys::demux::AccessUnit unit;
    while (true) {
      auto more = demuxer->next(unit);
      if (!more || !*more) break;
      ++units;
      bytes += unit.bytes.size();
    }
  }
  state.SetBytesProcessed(std::int64_t(bytes));
  state.SetItemsProcessed(std::int64_t(units));
  state.counters["AUs_per_pass"] = double(units) / double(state.iterations());
  state.counters["file_MB"] = double(std::filesystem::file_size(path)) / 1e6;
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}
BENCHMARK(BM_DemuxHourLongFile)->Unit(benchmark::kMillisecond);

void BM_ReportHourLongFile(benchmark::State& state) {
  const std::string& path = hour_long_file();
  for (auto _ : state) {
    auto demuxer = sys::demux::Demuxer::open_file(path);
    sys::ParseContext context;
    auto report = sys::demux::build_report(*demuxer, context);
    benchmark::DoNotOptimize(report);
  }
}
BENCHMARK(BM_ReportHourLongFile)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (std::getenv("M4FACE_BENCH_FILE") == nullptr) std::filesystem::remove(hour_long_file());
  return 0;
}
