// m4face fap encode|decode|stats|sweep: the FBA codec on .fap files, and the measurements of
// Abrantes & Pereira 1999 §V-A (bit rate, FAP PSNR, the quantisation and frame-rate sweeps).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "apps/m4face/commands.hpp"
#include "apps/m4face/progress.hpp"
#include "apps/m4face/svg_chart.hpp"
#include "systems/mp4/mp4_writer.hpp"
#include "visual/fap/fap_file.hpp"
#include "visual/fba/fap_evaluation.hpp"
#include "visual/fba/fba_encoder.hpp"
#include "visual/fba/fba_reader.hpp"

namespace m4f::app {
namespace {

namespace sys = systems;
namespace fba = visual::fba;
using json = nlohmann::ordered_json;
using visual::FapFrame;

struct CodingFlags {
  unsigned q = 1;
  std::optional<double> fps;
  unsigned intra_period = 25;
  bool symmetry = false;
  bool clamp = false;
  std::string plane_start_codes = "every";
};

void add_coding_flags(CLI::App& app, CodingFlags& flags) {
  app.add_option("--q", flags.q, "fap_quant: 0 lossless, 1..31 scale every FAP's quantisation step")
      ->check(CLI::Range(0u, 31u))
      ->capture_default_str();
  app.add_option("--fps", flags.fps, "coding frame rate, at most the file's (frames in between are skipped)")
      ->check(CLI::PositiveNumber);
  app.add_option("--intra-period", flags.intra_period, "planes from one intra plane to the next")
      ->check(CLI::Range(1u, 1024u))
      ->capture_default_str();
  app.add_flag("--symmetry", flags.symmetry, "left/right symmetry tool: send only the left FAP when left equals right");
  app.add_flag("--clamp", flags.clamp, "clamp values the widest alphabet cannot hold instead of stopping");
  app.add_option("--plane-start-codes", flags.plane_start_codes, "every plane, or intra planes only (saves 32 bits an inter plane)")
      ->check(CLI::IsMember({"every", "intra"}))
      ->capture_default_str();
}

fba::FbaEncoderOptions encoder_options(const CodingFlags& flags, double source_rate) {
  fba::FbaEncoderOptions options;
  options.fap_quant = flags.q;
  options.intra_period = flags.intra_period;
  options.source_frame_rate = source_rate;
  if (flags.fps && std::abs(*flags.fps - source_rate) > 1e-9) options.coding_frame_rate = flags.fps;
  options.left_right_symmetry = flags.symmetry;
  options.clamp = flags.clamp;
  options.start_code_every_plane = flags.plane_start_codes == "every";
  return options;
}

json coding_json(const fba::FbaEncoderOptions& options) {
  return {{"fap_quant", options.fap_quant},
          {"intra_period", options.intra_period},
          {"source_frame_rate", options.source_frame_rate},
          {"coding_frame_rate", options.coding_frame_rate.value_or(options.source_frame_rate)},
          {"symmetry", options.left_right_symmetry},
          {"clamp", options.clamp},
          {"plane_start_codes", options.start_code_every_plane ? "every" : "intra"}};
}

int fail(const char* command, const sys::Error& error, const std::string& file = {}) {
  sys::Error shown = error;
  if (shown.file.empty()) shown.file = file;
  std::fprintf(stderr, "m4face fap %s: %s\n", command, shown.describe().c_str());
  return 1;
}

void print_warnings(const char* command, const std::vector<sys::Warning>& warnings) {
  for (const auto& warning : warnings) std::fprintf(stderr, "m4face fap %s: warning: %s\n", command, warning.describe().c_str());
}

fba::FapFrameSource source_of(visual::FapFileReader& reader) {
  return [&reader](FapFrame& frame) { return reader.next(frame); };
}

fba::FapFrameSource source_of(fba::FbaFileReader& reader) {
  return [&reader](FapFrame& frame) -> sys::Result<bool> {
    fba::FbaFrame decoded;
    M4F_TRY_ASSIGN(const bool got, reader.next(decoded));
    if (got) frame = std::move(decoded.faps);
    return got;
  };
}

std::string kbps(double bits_per_second) { return fmt::format("{:.3f}", bits_per_second / 1000); }

json number_or_string(double value) {
  if (std::isnan(value)) return nullptr;
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return value;
}

std::string db_text(double value) {
  if (std::isnan(value)) return "n/a";
  if (std::isinf(value)) return "inf";
  return fmt::format("{:.2f}", value);
}

// ---- encode ----

struct EncodeOptions {
  std::string input, output;
  CodingFlags coding;
  bool json = false;
};

// Where the packets go: a raw stream (file or stdout) or one FBA track of an MP4 file.
class PacketSink {
 public:
  virtual ~PacketSink() = default;
  virtual sys::Result<void> write(const fba::FbaPacket& packet) = 0;
  virtual sys::Result<void> finish(std::uint64_t frames_in) = 0;
  // The stream's bytes as stored: a raw file's size, or the sum of the MP4 track's AUs.
  virtual std::uint64_t bytes_written() const = 0;
};

class RawSink final : public PacketSink {
 public:
  static sys::Result<std::unique_ptr<RawSink>> create(const std::string& path, const fba::FbaEncoder& encoder) {
    std::FILE* file = path == "-" ? stdout : std::fopen(path.c_str(), "wb");
    if (file == nullptr) return sys::make_error(sys::Errc::Io, fmt::format("cannot create {}", path));
    return std::unique_ptr<RawSink>(new RawSink(file, path, encoder));
  }
  ~RawSink() override {
    if (file_ != nullptr && file_ != stdout) std::fclose(file_);
  }
  sys::Result<void> write(const fba::FbaPacket& packet) override { return put(writer_.append(packet)); }
  sys::Result<void> finish(std::uint64_t) override {
    M4F_TRY(put(writer_.finish()));
    const bool flushed = std::fflush(file_) == 0;
    const bool closed = file_ == stdout || std::fclose(file_) == 0;
    file_ = nullptr;
    if (!flushed || !closed) return sys::make_error(sys::Errc::Io, fmt::format("cannot finish {}", path_));
    return {};
  }
  std::uint64_t bytes_written() const override { return written_; }

 private:
  RawSink(std::FILE* file, std::string path, const fba::FbaEncoder& encoder) : file_(file), path_(std::move(path)), writer_(encoder) {}
  sys::Result<void> put(const std::vector<std::uint8_t>& bytes) {
    if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
      return sys::make_error(sys::Errc::Io, fmt::format("cannot write {}", path_));
    written_ += bytes.size();
    return {};
  }
  std::FILE* file_;
  std::string path_;
  fba::FbaRawWriter writer_;
  std::uint64_t written_ = 0;
};

// An mp4v track (stream type 4, OTI 0x20) whose DecoderSpecificInfo holds the FBA object headers
// (decision F16). The timescale counts sixteenths of the frame rate, so every duration is exact.
class Mp4Sink final : public PacketSink {
 public:
  static sys::Result<std::unique_ptr<Mp4Sink>> create(const std::string& path, const fba::FbaEncoder& encoder) {
    M4F_TRY_ASSIGN(auto writer, sys::mp4::Mp4Writer::create(path));
    const fba::FbaFrameRate& rate = encoder.frame_rate();
    sys::mp4::TrackConfig track;
    track.track_id = 1;
    track.timescale = (rate.integer * 16u + rate.sixteenths) * (rate.drop ? 1000u : 1u);
    track.in_root_od = true;
    track.esd.decoder_config.stream_type = 0x04;
    track.esd.decoder_config.object_type_indication = 0x20;
    track.esd.decoder_config.decoder_specific_info = encoder.decoder_specific_info();
    auto sink = std::unique_ptr<Mp4Sink>(new Mp4Sink(std::move(writer), rate.drop ? 16u * 1001u : 16u));
    sink->track_ = sink->writer_.add_track(std::move(track));
    return sink;
  }
  sys::Result<void> write(const fba::FbaPacket& packet) override {
    if (held_) M4F_TRY(put(*held_, packet.frame_index));
    held_ = packet;
    return {};
  }
  sys::Result<void> finish(std::uint64_t frames_in) override {
    if (held_) M4F_TRY(put(*held_, frames_in));
    return writer_.finish();
  }
  std::uint64_t bytes_written() const override { return written_; }

 private:
  Mp4Sink(sys::mp4::Mp4Writer writer, std::uint32_t frame_ticks) : writer_(std::move(writer)), frame_ticks_(frame_ticks) {}
  sys::Result<void> put(const fba::FbaPacket& packet, std::uint64_t next_frame) {
    const std::uint64_t ticks = (next_frame - packet.frame_index) * frame_ticks_;
    if (ticks > 0xFFFFFFFFu) return sys::make_error(sys::Errc::LimitExceeded, "a sample lasts longer than stts can say");
    written_ += packet.bytes.size();
    return writer_.write_sample(track_, packet.bytes, std::uint32_t(ticks), packet.intra);
  }
  sys::mp4::Mp4Writer writer_;
  std::uint32_t frame_ticks_;
  std::size_t track_ = 0;
  std::optional<fba::FbaPacket> held_;
  std::uint64_t written_ = 0;
};

bool is_mp4_name(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = char(std::tolower(static_cast<unsigned char>(c)));
  return extension == ".mp4" || extension == ".m4v";
}

int run_encode(const EncodeOptions& o) {
  if (o.json && o.output == "-") {
    std::fprintf(stderr, "m4face fap encode: --json writes to stdout; give -o a file\n");
    return 2;
  }
  auto reader = visual::FapFileReader::open_file(o.input);
  if (!reader) return fail("encode", reader.error(), o.input);
  const auto options = encoder_options(o.coding, reader->header().frame_rate);
  auto encoder = fba::FbaEncoder::create(options);
  if (!encoder) return fail("encode", encoder.error(), o.input);
  std::unique_ptr<PacketSink> sink;
  if (is_mp4_name(o.output)) {
    auto created = Mp4Sink::create(o.output, *encoder);
    if (!created) return fail("encode", created.error(), o.output);
    sink = std::move(*created);
  } else {
    auto created = RawSink::create(o.output, *encoder);
    if (!created) return fail("encode", created.error(), o.output);
    sink = std::move(*created);
  }
  const auto abandon = [&](const sys::Error& error, const std::string& file) {
    sink.reset();
    if (o.output != "-") std::filesystem::remove(o.output);
    return fail("encode", error, file);
  };
  const auto write_all = [&](const std::vector<fba::FbaPacket>& packets) -> sys::Result<void> {
    for (const auto& packet : packets) M4F_TRY(sink->write(packet));
    return {};
  };
  Progress progress("encoding", reader->header().frame_count);
  FapFrame frame;
  for (;;) {
    auto more = reader->next(frame);
    if (!more) return abandon(more.error(), o.input);
    if (!*more) break;
    auto packets = encoder->encode(frame);
    if (!packets) return abandon(packets.error(), o.input);
    if (auto written = write_all(*packets); !written) return abandon(written.error(), o.output);
    progress.advance();
  }
  auto rest = encoder->finish();
  if (!rest) return abandon(rest.error(), o.input);
  if (auto written = write_all(*rest); !written) return abandon(written.error(), o.output);
  if (auto finished = sink->finish(encoder->stats().frames_in); !finished) return abandon(finished.error(), o.output);
  progress.done();
  print_warnings("encode", reader->warnings());
  print_warnings("encode", encoder->warnings());

  const fba::FbaEncoderStats& stats = encoder->stats();
  const double seconds = double(stats.frames_in) / options.source_frame_rate;
  const std::uint64_t stream_bits = sink->bytes_written() * 8;
  const double rate = seconds > 0 ? double(stream_bits) / seconds : 0;
  if (o.json) {
    std::cout << json{{"schema", "m4face-fap-encode/1"},
                      {"input", o.input},
                      {"output", o.output},
                      {"coding", coding_json(options)},
                      {"frames_in", stats.frames_in},
                      {"frames_coded", stats.frames_coded},
                      {"frames_skipped", stats.frames_skipped},
                      {"intra_planes", stats.intra_planes},
                      {"inter_planes", stats.inter_planes},
                      {"seconds", seconds},
                      {"stream_bits", stream_bits},
                      {"packet_bits", stats.packet_bits},
                      {"plane_bits", stats.plane_bits},
                      {"header_bits", encoder->decoder_specific_info().size() * 8},
                      {"bitrate_bps", rate},
                      {"clamped_values", stats.clamped_values},
                      {"symmetric_faps", stats.symmetric_faps}}
                     .dump(2)
              << "\n";
  }
  std::fprintf(stderr, "m4face fap encode: %s: %llu frames (%llu coded, %llu skipped; %llu intra planes), %.2f s, %llu bits, %s kbit/s",
               o.output.c_str(), (unsigned long long)stats.frames_in, (unsigned long long)stats.frames_coded,
               (unsigned long long)stats.frames_skipped, (unsigned long long)stats.intra_planes, seconds,
               (unsigned long long)stream_bits, kbps(rate).c_str());
  if (options.clamp) std::fprintf(stderr, "; %llu values clamped", (unsigned long long)stats.clamped_values);
  std::fprintf(stderr, "\n");
  return 0;
}

// ---- decode ----

struct DecodeOptions {
  std::string input, output;
  std::optional<std::uint32_t> es_id;
};

int run_decode(const DecodeOptions& o) {
  // The .fap header states the frame count, so a first pass counts the frames (in bounded memory).
  auto counter = fba::FbaFileReader::open_file(o.input, {}, o.es_id);
  if (!counter) return fail("decode", counter.error(), o.input);
  std::uint64_t frames = 0;
  std::optional<sys::Error> failure;
  double rate = 0;
  fba::FbaFrame frame;
  for (;;) {
    auto got = counter->next(frame);
    if (!got) {
      failure = got.error();
      break;
    }
    if (!*got) break;
    if (frames++ == 0) rate = counter->frame_rate();
  }
  print_warnings("decode", counter->decoder().warnings());
  if (frames == 0) {
    if (failure) return fail("decode", *failure, o.input);
    return fail("decode", sys::make_error(sys::Errc::Invalid, "the stream holds no frames"), o.input);
  }

  auto reader = fba::FbaFileReader::open_file(o.input, {}, o.es_id);
  if (!reader) return fail("decode", reader.error(), o.input);
  visual::FapFileHeader header;
  header.name = std::filesystem::path(o.input).stem().string();
  header.frame_rate = rate;
  header.frame_count = frames;
  auto writer = visual::FapFileWriter::create(o.output, header);
  if (!writer) return fail("decode", writer.error(), o.output);
  Progress progress("decoding", frames);
  for (std::uint64_t i = 0; i < frames; ++i) {
    auto got = reader->next(frame);
    if (!got || !*got) return fail("decode", sys::make_error(sys::Errc::Io, "the stream changed between passes"), o.input);
    if (auto written = writer->write(fba::complete_faps(frame.faps)); !written) return fail("decode", written.error(), o.output);
    progress.advance();
  }
  if (auto finished = writer->finish(); !finished) return fail("decode", finished.error(), o.output);
  progress.done();
  std::fprintf(stderr, "m4face fap decode: %s: %llu frames at %g Hz from %s%s\n", o.output.c_str(), (unsigned long long)frames, rate,
               o.input.c_str(), reader->es_id() ? fmt::format(" (ES {})", *reader->es_id()).c_str() : "");
  if (failure) {
    fail("decode", *failure, o.input);
    std::fprintf(stderr, "m4face fap decode: kept the %llu frames decoded before the error\n", (unsigned long long)frames);
    return 1;
  }
  return 0;
}

// ---- stats ----

struct StatsOptions {
  std::string original;
  std::optional<std::string> versus;
  std::optional<std::uint32_t> es_id;
  CodingFlags coding;
  bool json = false;
};

json psnr_json(const fba::FapPsnr& psnr) {
  json terms = json::array();
  for (const auto& term : psnr.terms) {
    terms.push_back({{"fap", term.fap},
                     {"name", visual::kFapTable[std::size_t(term.fap - 1)].name},
                     {"min", term.min},
                     {"max", term.max},
                     {"range", term.range()},
                     {"frames", term.frames},
                     {"mse", term.mse},
                     {"psnr_db", number_or_string(term.psnr_db())}});
  }
  return {{"psnr_db", number_or_string(psnr.db)},
          {"n_fap", psnr.fap_count()},
          {"floored", psnr.floored},
          {"frames", psnr.frames},
          {"constant_faps", psnr.constant_faps},
          {"faps", terms}};
}

void print_psnr(const fba::FapPsnr& psnr) {
  fmt::print("FAP PSNR: {} dB over {} FAPs{}\n", db_text(psnr.db), psnr.fap_count(), psnr.floored ? " (exact FAPs counted at the one-unit floor)" : "");
  if (!psnr.constant_faps.empty()) {
    std::string list;
    for (const int fap : psnr.constant_faps) list += fmt::format("{}{}", list.empty() ? "" : " ", fap);
    fmt::print("constant FAPs, left out: {}\n", list);
  }
  fmt::print("{:>4} {:<24} {:>7} {:>7} {:>7} {:>12} {:>9}\n", "fap", "name", "min", "max", "range", "mse", "psnr_db");
  for (const auto& term : psnr.terms) {
    fmt::print("{:>4} {:<24} {:>7} {:>7} {:>7} {:>12.4f} {:>9}\n", term.fap, visual::kFapTable[std::size_t(term.fap - 1)].name,
               term.min, term.max, term.range(), term.mse, db_text(term.psnr_db()));
  }
}

int run_stats(const StatsOptions& o) {
  auto original = visual::FapFileReader::open_file(o.original);
  if (!original) return fail("stats", original.error(), o.original);
  const double rate = original->header().frame_rate;
  json out{{"schema", "m4face-fap-stats/1"}, {"original", o.original}, {"frame_rate", rate}};
  fba::FapPsnr psnr;
  std::optional<double> bitrate;
  if (o.versus) {
    std::uint64_t frames = 0;
    auto counted = [&](FapFrame& frame) -> sys::Result<bool> {
      M4F_TRY_ASSIGN(const bool got, original->next(frame));
      frames += got ? 1 : 0;
      return got;
    };
    out["reconstruction"] = *o.versus;
    std::string extension = std::filesystem::path(*o.versus).extension().string();
    if (extension == ".fap") {
      auto recon = visual::FapFileReader::open_file(*o.versus);
      if (!recon) return fail("stats", recon.error(), *o.versus);
      auto compared = fba::compare_fap_sequences(counted, source_of(*recon), std::nullopt);
      if (!compared) return fail("stats", compared.error());
      psnr = std::move(*compared);
    } else {
      auto recon = fba::FbaFileReader::open_file(*o.versus, {}, o.es_id);
      if (!recon) return fail("stats", recon.error(), *o.versus);
      auto compared = fba::compare_fap_sequences(counted, source_of(*recon));
      if (!compared) return fail("stats", compared.error());
      psnr = std::move(*compared);
      const double seconds = double(frames) / rate;
      if (seconds > 0) bitrate = double(recon->stream_bits()) / seconds;
    }
    out["frames"] = frames;
    out["seconds"] = double(frames) / rate;
  } else {
    const auto options = encoder_options(o.coding, rate);
    fba::EvaluationOptions evaluation;
    evaluation.encoder = options;
    auto evaluated = fba::evaluate_coding(source_of(*original), evaluation);
    if (!evaluated) return fail("stats", evaluated.error(), o.original);
    psnr = evaluated->psnr;
    bitrate = evaluated->bitrate_bps;
    out["coding"] = coding_json(options);
    out["frames"] = evaluated->stats.frames_in;
    out["seconds"] = evaluated->seconds;
    out["frames_coded"] = evaluated->stats.frames_coded;
    out["packet_bits"] = evaluated->stats.packet_bits;
    out["header_bits"] = evaluated->header_bits;
    out["clamped_values"] = evaluated->stats.clamped_values;
  }
  print_warnings("stats", original->warnings());
  out["bitrate_bps"] = bitrate ? json(*bitrate) : json(nullptr);
  out["faps_used"] = psnr.fap_count() + int(psnr.constant_faps.size());
  out["psnr"] = psnr_json(psnr);
  if (o.json) {
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  fmt::print("{}: {} frames at {:g} Hz ({:.2f} s), {} FAPs used\n", o.original, out["frames"].get<std::uint64_t>(), rate,
             out["seconds"].get<double>(), out["faps_used"].get<int>());
  if (o.versus) fmt::print("reconstruction: {}\n", *o.versus);
  else fmt::print("coded with fap_quant {}, {:g} Hz{}{}\n", o.coding.q, o.coding.fps.value_or(rate), o.coding.symmetry ? ", symmetry" : "",
                  o.coding.clamp ? ", clamp" : "");
  if (bitrate) fmt::print("bit rate: {} kbit/s\n", kbps(*bitrate));
  print_psnr(psnr);
  return 0;
}

// ---- sweep ----

struct SweepOptions {
  std::vector<std::string> inputs;
  std::string directory = ".";
  unsigned q_max = 31;
  std::vector<double> rates;  // empty: the file's rate divided by 1, 2, 3 and 4
  unsigned intra_period = 25;
  bool clamp = false;
  std::string plane_start_codes = "every";
  bool json = false;
};

struct SweepRun {
  unsigned q = 1;
  double fps = 0;
  bool symmetry = false;
  fba::CodingEvaluation result;
};

struct SweepSequence {
  std::string name, file;
  double frame_rate = 0;
  std::vector<SweepRun> quant, rate;
};

sys::Result<fba::CodingEvaluation> evaluate_file(const std::string& path, const fba::FbaEncoderOptions& options) {
  M4F_TRY_ASSIGN(auto reader, visual::FapFileReader::open_file(path));
  fba::EvaluationOptions evaluation;
  evaluation.encoder = options;
  return fba::evaluate_coding(source_of(reader), evaluation);
}

double saving_percent(double rate, double reference) { return reference > 0 ? 100 * (1 - rate / reference) : 0; }

const SweepRun* find_run(const std::vector<SweepRun>& runs, double fps, bool symmetry) {
  for (const auto& run : runs) {
    if (std::abs(run.fps - fps) < 1e-9 && run.symmetry == symmetry) return &run;
  }
  return nullptr;
}

sys::Result<void> write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary);
  file << text;
  file.close();
  if (!file) return sys::make_error(sys::Errc::Io, fmt::format("cannot write {}", path.string()));
  return {};
}

std::string file_label(const std::string& name) {
  std::string label;
  for (const char c : name) label.push_back(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_');
  return label;
}

sys::Result<std::vector<std::string>> write_sweep(const SweepOptions& o, const std::vector<SweepSequence>& sequences) {
  const std::filesystem::path dir(o.directory);
  std::vector<std::string> written;
  const auto write = [&](const std::string& name, const std::string& text) -> sys::Result<void> {
    M4F_TRY(write_text(dir / name, text));
    written.push_back((dir / name).string());
    return {};
  };
  std::string quant_csv = "sequence,fap_quant,frames,seconds,packet_bits,kbps,plane_kbps,psnr_db,n_fap,floored\n";
  std::string rate_csv = "sequence,source_fps,coding_fps,symmetry,frames_coded,packet_bits,kbps,saving_vs_full_rate_pct,saving_vs_no_symmetry_pct,psnr_db\n";
  std::string time_csv = "sequence,coding_fps,symmetry,window_start_s,kbps\n";
  std::vector<ChartSeries> quant_series, psnr_series, rate_series;
  for (std::size_t k = 0; k < sequences.size(); ++k) {
    const SweepSequence& s = sequences[k];
    ChartSeries by_q{s.name, {}}, by_rate{s.name, {}};
    for (const SweepRun& run : s.quant) {
      const auto& r = run.result;
      quant_csv += fmt::format("{},{},{},{:.4f},{},{:.4f},{:.4f},{},{},{}\n", s.name, run.q, r.stats.frames_in, r.seconds, r.stats.packet_bits,
                               r.bitrate_bps / 1000, double(r.stats.plane_bits) / r.seconds / 1000, db_text(r.psnr.db), r.psnr.fap_count(),
                               r.psnr.floored ? 1 : 0);
      by_q.points.emplace_back(run.q, r.bitrate_bps / 1000);
      by_rate.points.emplace_back(r.bitrate_bps / 1000, r.psnr.db);
    }
    quant_series.push_back(std::move(by_q));
    psnr_series.push_back(std::move(by_rate));
    for (const bool symmetry : {false, true}) {
      ChartSeries series{s.name + (symmetry ? " left" : ""), {}, int(k), symmetry};
      const SweepRun* full = find_run(s.rate, s.frame_rate, symmetry);
      for (const SweepRun& run : s.rate) {
        if (run.symmetry != symmetry) continue;
        const auto& r = run.result;
        const SweepRun* plain = find_run(s.rate, run.fps, false);
        rate_csv += fmt::format("{},{:g},{:.4f},{},{},{},{:.4f},{:.2f},{:.2f},{}\n", s.name, s.frame_rate, run.fps, symmetry ? 1 : 0,
                                r.stats.frames_coded, r.stats.packet_bits, r.bitrate_bps / 1000,
                                full ? saving_percent(r.bitrate_bps, full->result.bitrate_bps) : 0.0,
                                plain ? saving_percent(r.bitrate_bps, plain->result.bitrate_bps) : 0.0, db_text(r.psnr.db));
        series.points.emplace_back(run.fps, r.bitrate_bps / 1000);
        for (std::size_t w = 0; w < r.bitrate_per_window.size(); ++w) {
          time_csv += fmt::format("{},{:.4f},{},{:g},{:.4f}\n", s.name, run.fps, symmetry ? 1 : 0, double(w), r.bitrate_per_window[w] / 1000);
        }
      }
      rate_series.push_back(std::move(series));
    }
    std::vector<ChartSeries> over_time;
    for (const SweepRun& run : s.rate) {
      if (run.symmetry) continue;
      ChartSeries series{fmt::format("{:.2f} Hz", run.fps), {}};
      for (std::size_t w = 0; w < run.result.bitrate_per_window.size(); ++w)
        series.points.emplace_back(double(w), run.result.bitrate_per_window[w] / 1000);
      over_time.push_back(std::move(series));
    }
    M4F_TRY(write("bitrate-over-time-" + file_label(s.name) + ".svg",
                  line_chart_svg({s.name + ": bit rate in 1 s windows, fap_quant 1 (Fig. 9)", "time (s)", "kbit/s"}, over_time)));
  }
  M4F_TRY(write("bitrate-vs-quant.csv", quant_csv));
  M4F_TRY(write("bitrate-vs-quant.svg",
                line_chart_svg({"Average bit rate versus fap_quant, frame-based mode (Fig. 6)", "fap_quant", "kbit/s"}, quant_series)));
  M4F_TRY(write("psnr-vs-bitrate.svg",
                line_chart_svg({"FAP PSNR versus bit rate, fap_quant 1 to " + std::to_string(o.q_max) + " (Fig. 8)", "kbit/s", "FAP PSNR (dB)", false},
                               psnr_series)));
  M4F_TRY(write("bitrate-vs-rate.csv", rate_csv));
  M4F_TRY(write("bitrate-vs-rate.svg",
                line_chart_svg({"Average bit rate versus coding frame rate, fap_quant 1 (Table II)", "coding frame rate (Hz)", "kbit/s"}, rate_series)));
  M4F_TRY(write("bitrate-over-time.csv", time_csv));
  return written;
}

int run_sweep(const SweepOptions& o) {
  std::vector<SweepSequence> sequences;
  std::vector<std::vector<double>> rates_of;
  for (const std::string& input : o.inputs) {
    auto reader = visual::FapFileReader::open_file(input);
    if (!reader) return fail("sweep", reader.error(), input);
    SweepSequence sequence;
    sequence.file = input;
    sequence.name = std::filesystem::path(input).stem().string();
    sequence.frame_rate = reader->header().frame_rate;
    std::vector<double> rates = o.rates;
    if (rates.empty()) {
      for (const double divisor : {1.0, 2.0, 3.0, 4.0}) rates.push_back(sequence.frame_rate / divisor);
    }
    for (const double rate : rates) {
      if (rate > sequence.frame_rate + 1e-9)
        return fail("sweep", sys::make_error(sys::Errc::Invalid, fmt::format("coding rate {:g} Hz is above the file's {:g} Hz", rate, sequence.frame_rate)), input);
    }
    sequences.push_back(std::move(sequence));
    rates_of.push_back(std::move(rates));
  }
  std::error_code made;
  std::filesystem::create_directories(o.directory, made);
  if (made) return fail("sweep", sys::make_error(sys::Errc::Io, fmt::format("cannot create {}: {}", o.directory, made.message())));

  std::uint64_t total = 0;
  for (const auto& rates : rates_of) total += o.q_max + 2 * rates.size();
  Progress progress("sweeping", total);
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    SweepSequence& s = sequences[i];
    CodingFlags flags;
    flags.intra_period = o.intra_period;
    flags.clamp = o.clamp;
    flags.plane_start_codes = o.plane_start_codes;
    for (unsigned q = 1; q <= o.q_max; ++q) {
      flags.q = q;
      auto result = evaluate_file(s.file, encoder_options(flags, s.frame_rate));
      if (!result) return fail("sweep", result.error(), s.file);
      s.quant.push_back({q, s.frame_rate, false, std::move(*result)});
      progress.advance();
    }
    flags.q = 1;
    for (const bool symmetry : {false, true}) {
      for (const double rate : rates_of[i]) {
        flags.fps = rate;
        flags.symmetry = symmetry;
        auto result = evaluate_file(s.file, encoder_options(flags, s.frame_rate));
        if (!result) return fail("sweep", result.error(), s.file);
        s.rate.push_back({1, rate, symmetry, std::move(*result)});
        progress.advance();
      }
    }
  }
  auto written = write_sweep(o, sequences);
  progress.done();
  if (!written) return fail("sweep", written.error());

  if (o.json) {
    json out{{"schema", "m4face-fap-sweep/1"}, {"files", *written}};
    json list = json::array();
    for (const SweepSequence& s : sequences) {
      json quant = json::array(), rate = json::array();
      for (const SweepRun& run : s.quant) {
        quant.push_back({{"fap_quant", run.q}, {"bitrate_bps", run.result.bitrate_bps}, {"psnr_db", number_or_string(run.result.psnr.db)},
                         {"floored", run.result.psnr.floored}});
      }
      for (const SweepRun& run : s.rate) {
        const SweepRun* full = find_run(s.rate, s.frame_rate, run.symmetry);
        rate.push_back({{"coding_fps", run.fps}, {"symmetry", run.symmetry}, {"bitrate_bps", run.result.bitrate_bps},
                        {"saving_vs_full_rate_pct", full ? saving_percent(run.result.bitrate_bps, full->result.bitrate_bps) : 0.0},
                        {"psnr_db", number_or_string(run.result.psnr.db)}});
      }
      list.push_back({{"name", s.name}, {"file", s.file}, {"frame_rate", s.frame_rate}, {"frames", s.quant.empty() ? 0 : s.quant[0].result.stats.frames_in},
                      {"quant", quant}, {"rates", rate}});
    }
    out["sequences"] = list;
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  fmt::print("{:<20} {:>8} {:>10} {:>10} {:>11} {:>10}\n", "sequence", "fps", "kbit/s", "vs full", "left kbit/s", "symmetry");
  for (const SweepSequence& s : sequences) {
    const SweepRun* full = find_run(s.rate, s.frame_rate, false);
    for (const SweepRun& run : s.rate) {
      if (run.symmetry) continue;
      const SweepRun* left = find_run(s.rate, run.fps, true);
      const double change = full ? -saving_percent(run.result.bitrate_bps, full->result.bitrate_bps) : 0.0;
      const double symmetry_change = left ? -saving_percent(left->result.bitrate_bps, run.result.bitrate_bps) : 0.0;
      fmt::print("{:<20} {:>8.2f} {:>10} {:>9.1f}% {:>11} {:>9.1f}%\n", s.name, run.fps, kbps(run.result.bitrate_bps), change + 0.0,
                 left ? kbps(left->result.bitrate_bps) : "-", symmetry_change + 0.0);
    }
  }
  for (const auto& file : *written) std::fprintf(stderr, "m4face fap sweep: wrote %s\n", file.c_str());
  return 0;
}

}  // namespace

Runner add_fap_command(CLI::App& app) {
  app.require_subcommand(1);
  auto encode = std::make_shared<EncodeOptions>();
  CLI::App* encode_app = app.add_subcommand("encode", "Encode a .fap file as an FBA stream (raw .fba, or an MP4 track for -o *.mp4)");
  encode_app->add_option("input", encode->input, ".fap file")->required();
  encode_app->add_option("-o,--output", encode->output, "output .fba (- for stdout) or .mp4")->required();
  add_coding_flags(*encode_app, encode->coding);
  encode_app->add_flag("--json", encode->json, "print the coding statistics as JSON on stdout");

  auto decode = std::make_shared<DecodeOptions>();
  CLI::App* decode_app = app.add_subcommand("decode", "Decode an FBA stream (raw .fba or the FBA track of an MP4 file) to a .fap file");
  decode_app->add_option("input", decode->input, ".fba or .mp4 file")->required();
  decode_app->add_option("-o,--output", decode->output, "output .fap file")->required();
  decode_app->add_option("--es-id", decode->es_id, "the FBA stream of an MP4 file (default: the first)");

  auto stats = std::make_shared<StatsOptions>();
  CLI::App* stats_app = app.add_subcommand(
      "stats", "Bit rate and FAP PSNR (Abrantes & Pereira 1999 §V-A) of a .fap file coded with the given options, or against --vs");
  stats_app->add_option("original", stats->original, "original .fap file")->required();
  stats_app->add_option("--vs", stats->versus, "a reconstruction to compare with: .fap, .fba or .mp4");
  stats_app->add_option("--es-id", stats->es_id, "the FBA stream of an MP4 reconstruction");
  add_coding_flags(*stats_app, stats->coding);
  stats_app->add_flag("--json", stats->json, "print JSON");

  auto sweep = std::make_shared<SweepOptions>();
  CLI::App* sweep_app = app.add_subcommand(
      "sweep", "Bit rate and PSNR against fap_quant (Fig. 6, 8) and coding frame rate with and without symmetry (Table II, Fig. 9): CSV and SVG");
  sweep_app->add_option("inputs", sweep->inputs, ".fap files, one series each")->required();
  sweep_app->add_option("-o,--output-dir", sweep->directory, "directory for the CSV and SVG files")->capture_default_str();
  sweep_app->add_option("--q-max", sweep->q_max, "the largest fap_quant of the sweep")->check(CLI::Range(1u, 31u))->capture_default_str();
  sweep_app->add_option("--rates", sweep->rates, "coding frame rates (default: the file's rate / 1, 2, 3, 4)")->delimiter(',');
  sweep_app->add_option("--intra-period", sweep->intra_period, "planes from one intra plane to the next")
      ->check(CLI::Range(1u, 1024u))
      ->capture_default_str();
  sweep_app->add_flag("--clamp", sweep->clamp, "clamp values the widest alphabet cannot hold");
  sweep_app->add_option("--plane-start-codes", sweep->plane_start_codes, "every plane, or intra planes only")
      ->check(CLI::IsMember({"every", "intra"}))
      ->capture_default_str();
  sweep_app->add_flag("--json", sweep->json, "print the results as JSON");

  return [=] {
    if (encode_app->parsed()) return run_encode(*encode);
    if (decode_app->parsed()) return run_decode(*decode);
    if (stats_app->parsed()) return run_stats(*stats);
    return run_sweep(*sweep);
  };
}

}  // namespace m4f::app
