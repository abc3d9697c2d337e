// BIFS decoding throughput: MB/s of BIFS payload and nodes/s, on the largest scenes of the
// corpus (when M4FACE_CORPUS is set) and on a synthetic 100k-vertex IndexedFaceSet, quantised and
// not; plus the memory of long command streams, which must stay flat.
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bifs/decoder/decoder.hpp"
#include "systems/demux/demuxer.hpp"
#include "systems/mp4/mp4_writer.hpp"
#include "tests/support/bifs_bits.hpp"

namespace {

namespace fs = std::filesystem;
namespace sys = m4f::systems;
namespace bifs = m4f::bifs;
using m4f::test::write_list_field;
using m4f::test::write_scene_replace_header;
using m4f::test::write_shape_face_set_coord;
using m4f::test::write_top_group_children;
using m4f::test::write_node_header;

constexpr std::size_t kLargestScenes = 5;

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return double(usage.ru_maxrss) / 1024.0;
}

// Resident memory now (not the peak), for growth over a stream.
double current_rss_mib() {
  std::ifstream statm("/proc/self/statm");
  std::uint64_t size = 0, resident = 0;
  statm >> size >> resident;
  return double(resident) * double(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

// ---- corpus scenes ----

// The BIFS command streams of one file, their AUs read into memory in decoding order.
struct CorpusScene {
  std::string name;  // group/scene
  std::map<std::uint32_t, sys::od::BifsConfig> configs;  // by ES_ID
  std::vector<std::pair<std::uint32_t, std::vector<std::uint8_t>>> units;
  std::uint64_t bytes = 0;
};

std::optional<CorpusScene> load_scene(const fs::path& file) {
  auto demuxer = sys::demux::Demuxer::open_file(file.string());
  if (!demuxer) return std::nullopt;
  sys::ParseContext context;
  CorpusScene scene;
  scene.name = file.parent_path().parent_path().filename().string() + "/" + file.parent_path().filename().string();
  std::vector<std::uint32_t> selected;
  for (const auto& stream : demuxer->streams()) {
    const auto& config = stream.esd.decoder_config;
    if (config.stream_type != 0x03 || !config.decoder_specific_info) continue;
    auto bifs_config = sys::od::parse_bifs_config(*config.decoder_specific_info, config.object_type_indication, context);
    if (!bifs_config || !bifs_config->is_command_stream) continue;
    scene.configs[stream.es_id] = *bifs_config;
    selected.push_back(stream.es_id);
  }
  if (selected.empty()) return std::nullopt;
  demuxer->select(selected);
  sys::demux::AccessUnit unit;
  while (true) {
    auto more = demuxer->next(unit);
    if (!more) return std::nullopt;
    if (!*more) break;
    scene.bytes += unit.bytes.size();
    scene.units.emplace_back(unit.es_id, std::move(unit.bytes));
  }
  return scene;
}

// The scenes with the most BIFS command-stream bytes.
std::vector<CorpusScene> largest_scenes(const fs::path& corpus) {
  std::vector<CorpusScene> scenes;
  std::error_code error;
  for (const auto& group : fs::directory_iterator(corpus / "bifs", error)) {
    if (!group.is_directory()) continue;
    for (const auto& folder : fs::directory_iterator(group.path())) {
      const fs::path file = folder.path() / "scene.mp4";
      if (!fs::exists(file)) continue;
      if (auto scene = load_scene(file)) scenes.push_back(std::move(*scene));
    }
  }
  std::sort(scenes.begin(), scenes.end(), [](const auto& a, const auto& b) { return a.bytes > b.bytes; });
  if (scenes.size() > kLargestScenes) scenes.resize(kLargestScenes);
  return scenes;
}

struct Pass {
  std::uint64_t nodes = 0;  // created: decoded, PROTO bodies and their instances' copies included
  std::optional<sys::Error> error;
};

// Decodes every AU into a fresh graph, as a terminal loading the file does.
Pass decode_scene(const CorpusScene& scene) {
  bifs::SceneGraph graph;
  sys::ParseContext context;
  std::map<std::uint32_t, std::unique_ptr<bifs::Decoder>> decoders;
  for (const auto& [es_id, config] : scene.configs) decoders[es_id] = std::make_unique<bifs::Decoder>(config, graph, context);
  std::map<std::uint32_t, std::uint32_t> counts;
  Pass pass;
  for (const auto& [es_id, bytes] : scene.units) {
    auto decoded = decoders[es_id]->decode_access_unit(bytes, ++counts[es_id]);
    if (!decoded) {
      pass.error = decoded.error();
      break;
    }
  }
  pass.nodes = graph.nodes_created();
  return pass;
}

void BM_DecodeCorpusScene(benchmark::State& state, const CorpusScene& scene) {
  const Pass check = decode_scene(scene);
  if (check.error) {
    state.SkipWithError(check.error->describe().c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(decode_scene(scene).nodes);
  state.SetBytesProcessed(std::int64_t(scene.bytes * state.iterations()));
  state.counters["nodes_created"] = double(check.nodes);
  state.counters["nodes_per_s"] = benchmark::Counter(double(check.nodes * state.iterations()), benchmark::Counter::kIsRate);
  state.counters["bifs_bytes"] = double(scene.bytes);
  state.counters["AUs"] = double(scene.units.size());
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

// ---- a synthetic mesh ----

constexpr std::uint32_t kColumns = 400, kRows = 250;  // 100,000 vertices, 198,702 triangles
constexpr std::uint32_t kVertices = kColumns * kRows;
constexpr std::uint32_t kIndices = 4 * 2 * (kColumns - 1) * (kRows - 1);  // three corners and -1 a triangle
constexpr unsigned kPositionBits = 12;

sys::od::BifsConfig mesh_config() {
  sys::od::BifsConfig config;
  config.node_id_bits = 1;
  return config;
}

bifs::QuantizationParameters mesh_qp() {
  bifs::QuantizationParameters qp;
  qp.position3d_quant = true;
  qp.position3d_min = {-1, -1, -1};
  qp.position3d_max = {1, 1, 1};
  qp.position3d_bits = kPositionBits;
  return qp;
}

// SceneReplace of Group { children [ QuantizationParameter { position3D on 12 bits in [-1, 1] }
// Shape { geometry IndexedFaceSet { coord Coordinate { point [...] } coordIndex [...] } } ] }:
// a grid of kColumns x kRows vertices, two triangles a cell. Unquantised, without the QP: points
// as 32-bit floats, indices as 32-bit integers.
std::vector<std::uint8_t> mesh_scene(bool quantized) {
  sys::BitWriter out;
  const bifs::QuantizationParameters qp = mesh_qp();
  bifs::QuantState state;
  state.set_coord_count(kVertices);
  const auto put = [&](const bifs::FieldSpec& field, const bifs::FieldValue& value) {
    if (!bifs::encode_quantized(out, field, value, qp, state)) std::abort();
  };
  write_scene_replace_header(out);
  out.write(0, 1);  // no PROTOs
  write_top_group_children(out);
  if (quantized) {
    out.write(0, 1);
    m4f::test::write_position_qp(out, "SF3DNode", 1.0f, kPositionBits);
  }
  out.write(0, 1);
  write_shape_face_set_coord(out);
  write_node_header(out, "SFCoordinateNode", "Coordinate");
  out.write(0, 1);
  write_list_field(out, "Coordinate", "point");
  m4f::test::write_mf_vector_header(out, kVertices);
  const bifs::FieldSpec& point = m4f::test::field_spec("Coordinate", "point");
  for (std::uint32_t row = 0; row < kRows; ++row) {
    for (std::uint32_t column = 0; column < kColumns; ++column) {
      const bifs::Vec3f p{-1 + 2 * float(column) / (kColumns - 1), -1 + 2 * float(row) / (kRows - 1),
                          0.5f * std::sin(float(row + column) / 16)};
      if (quantized) {
        put(point, p);
      } else {
        for (const float component : {p.x, p.y, p.z}) m4f::test::write_float(out, component);
      }
    }
  }
  out.write(1, 1);  // end of Coordinate
  write_list_field(out, "IndexedFaceSet", "coordIndex");
  m4f::test::write_mf_vector_header(out, kIndices);
  const bifs::FieldSpec& coord_index = m4f::test::field_spec("IndexedFaceSet", "coordIndex");
  const auto index = [&](std::int32_t value) {
    if (quantized) put(coord_index, value);
    else out.write(std::uint32_t(value), 32);
  };
  for (std::uint32_t row = 0; row + 1 < kRows; ++row) {
    for (std::uint32_t column = 0; column + 1 < kColumns; ++column) {
      const auto corner = [&](std::uint32_t r, std::uint32_t c) { return std::int32_t(r * kColumns + c); };
      for (const auto& triangle : {std::array{corner(row, column), corner(row, column + 1), corner(row + 1, column)},
                                   std::array{corner(row, column + 1), corner(row + 1, column + 1), corner(row + 1, column)}}) {
        for (const std::int32_t i : triangle) index(i);
        index(-1);
      }
    }
  }
  out.write(0b111, 3);  // end of IndexedFaceSet, Shape, children
  out.write(1, 1);      // end of Group
  out.write(0, 2);      // no ROUTEs, no more commands
  out.align();
  return out.take();
}

// Whether the scene decodes to the mesh: so the timing cannot silently measure an error path.
std::string mesh_problem(const std::vector<std::uint8_t>& au) {
  bifs::SceneGraph graph;
  sys::ParseContext context;
  bifs::Decoder decoder(mesh_config(), graph, context);
  auto decoded = decoder.decode_access_unit(au, 1);
  if (!decoded) return decoded.error().describe();
  const auto coordinates = graph.find_all(m4f::test::node_spec("Coordinate").tag);
  const auto faces = graph.find_all(m4f::test::node_spec("IndexedFaceSet").tag);
  if (coordinates.size() != 1 || faces.size() != 1) return "not one Coordinate and one IndexedFaceSet";
  const auto& points = *coordinates[0]->get_if<std::vector<bifs::Vec3f>>("point");
  const auto& indices = *faces[0]->get_if<std::vector<std::int32_t>>("coordIndex");
  if (points.size() != kVertices) return std::to_string(points.size()) + " vertices";
  if (indices.size() != kIndices) return std::to_string(indices.size()) + " indices";
  if (std::abs(points.back().x - 1) > 1e-3f || indices[kIndices - 2] != std::int32_t(kVertices - 2)) return "wrong values";
  return {};
}

void BM_DecodeMesh(benchmark::State& state, bool quantized) {
  const std::vector<std::uint8_t> au = mesh_scene(quantized);
  if (const std::string problem = mesh_problem(au); !problem.empty()) {
    state.SkipWithError(problem.c_str());
    return;
  }
  std::uint64_t nodes = 0;
  for (auto _ : state) {
    bifs::SceneGraph graph;
    sys::ParseContext context;
    bifs::Decoder decoder(mesh_config(), graph, context);
    benchmark::DoNotOptimize(decoder.decode_access_unit(au, 1));
    nodes = graph.nodes_created();
  }
  state.SetBytesProcessed(std::int64_t(au.size() * state.iterations()));
  state.counters["AU_MB"] = double(au.size()) / 1e6;
  state.counters["nodes_created"] = double(nodes);
  state.counters["vertices_per_s"] = benchmark::Counter(double(kVertices) * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["indices_per_s"] = benchmark::Counter(double(kIndices) * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

// The quantised mesh as an MP4 (one BIFS track), for whole-command timings of `m4face scene`.
void write_mesh_file(const std::string& path) {
  auto writer = sys::mp4::Mp4Writer::create(path);
  if (!writer) std::abort();
  sys::mp4::TrackConfig scene;
  scene.track_id = 1;
  scene.in_root_od = true;
  scene.esd.decoder_config.stream_type = 0x03;
  scene.esd.decoder_config.object_type_indication = 0x01;
  scene.esd.decoder_config.decoder_specific_info = sys::od::encode_bifs_config(mesh_config());
  const auto track = writer->add_track(std::move(scene));
  if (!writer->write_sample(track, mesh_scene(true), 1000, true) || !writer->finish()) std::abort();
}

// ---- long command streams ----

// AU 0: SceneReplace of Group { children [ DEF T Transform {} ] }; then `count` AUs each of one
// FieldReplace of T.translation.
std::vector<std::vector<std::uint8_t>> field_replace_stream(std::uint32_t count) {
  std::vector<std::vector<std::uint8_t>> units;
  sys::BitWriter out;
  write_scene_replace_header(out);
  out.write(0, 1);  // no PROTOs
  write_top_group_children(out);
  out.write(0, 1);
  write_node_header(out, "SF3DNode", "Transform", 1, 1);
  out.write(0b1, 1);     // mask mode: no field
  out.write(0, 6);       // Transform has six DEF fields, none coded
  out.write(0b11, 2);    // end of children, of Group
  out.write(0, 2);
  out.align();
  units.push_back(out.take());
  for (std::uint32_t i = 0; i < count; ++i) {
    out.write(2, 2);  // Replace
    out.write(1, 2);  // a field
    out.write(0, 1);  // node ID 1
    m4f::test::write_in_field(out, "Transform", "translation");
    for (const float component : {float(i), 0.0f, -float(i)}) m4f::test::write_float(out, component);
    out.write(0, 1);
    out.align();
    units.push_back(out.take());
  }
  return units;
}

// AU 0: SceneReplace of DEF G Group {}; then `count` AUs each declaring PROTO 0 [] { Group {} },
// putting an instance of it in G.children in place of the last one, and deleting the declaration.
std::vector<std::vector<std::uint8_t>> proto_stream(std::uint32_t count) {
  std::vector<std::vector<std::uint8_t>> units;
  sys::BitWriter out;
  out.write(3, 2);
  out.write(0, 8);
  write_node_header(out, "SFTopNode", "Group", 1, 1);
  out.write(0b01, 2);
  out.write(0, 2);
  out.align();
  units.push_back(out.take());
  for (std::uint32_t i = 0; i < count; ++i) {
    out.write(0b0001, 4);   // ProtoInsert
    out.write(0, 8);
    out.write(0b10000, 5);  // moreProto, ID 0, no field, not EXTERNPROTO, no PROTO in the body
    write_node_header(out, "SFWorldNode", "Group");
    out.write(0b01, 2);
    out.write(0b00000, 5);  // no more body nodes, ROUTEs, quant/anim data or PROTOs
    out.write(1, 1);
    out.write(0b1001, 4);  // FieldReplace of G.children
    out.write(0, 1);
    m4f::test::write_in_field(out, "Group", "children");
    out.write(0b010, 3);
    m4f::test::write_proto_instance_header(out, "SF3DNode", 0, 1);
    out.write(0b01, 2);
    out.write(0b11, 2);
    out.write(0b0001, 4);  // ProtoDelete of [ 0 ]
    out.write(1, 8);
    out.write(0b1100, 4);
    out.write(0, 1);
    out.align();
    units.push_back(out.take());
  }
  return units;
}

sys::od::BifsConfig stream_config(bool protos) {
  sys::od::BifsConfig config = mesh_config();
  if (protos) {
    config.version = 2;
    config.proto_id_bits = 1;
  }
  return config;
}

void BM_LongStream(benchmark::State& state, bool protos) {
  const auto units = protos ? proto_stream(std::uint32_t(state.range(0))) : field_replace_stream(std::uint32_t(state.range(0)));
  double at_first_thousand = 0, at_end = 0;
  std::uint64_t nodes = 0;
  for (auto _ : state) {
    bifs::SceneGraph graph;
    sys::ParseContext context;
    bifs::Decoder decoder(stream_config(protos), graph, context);
    for (std::uint32_t i = 0; i < units.size(); ++i) {
      if (!decoder.decode_access_unit(units[i], i + 1)) {
        state.SkipWithError("an AU did not decode");
        return;
      }
      if (i == 1000) at_first_thousand = current_rss_mib();
    }
    at_end = current_rss_mib();
    nodes = graph.node_count();
  }
  state.SetItemsProcessed(std::int64_t(units.size() * state.iterations()));
  state.counters["rss_after_1000_AUs_MiB"] = at_first_thousand;
  state.counters["rss_at_end_MiB"] = at_end;
  state.counters["rss_growth_KiB"] = (at_end - at_first_thousand) * 1024;
  state.counters["nodes_alive_at_end"] = double(nodes);
}
// ---- ROUTE commands ----

constexpr unsigned kRouteIdBits = 17;     // 100,000 route IDs
constexpr unsigned kCoordinateIdBits = 9;  // 400 Coordinates: 160,000 paths

enum class RouteCase { DefInsert, DefInsertDelete, UnnamedInsert };

// AU 0: SceneReplace of Group { children [ Shape { geometry IndexedFaceSet { coord DEF Ci
// Coordinate {} } } x 400 ] }; then `count` AUs each of one RouteInsert of Ci.point TO Cj.point:
// DEF'd (IDs 1, 2, …; all C1 to C1) or not (each a new path); and for DefInsertDelete `count` AUs
// more, each a RouteDelete, in the order of insertion.
std::vector<std::vector<std::uint8_t>> route_stream(RouteCase kind, std::uint32_t count) {
  std::vector<std::vector<std::uint8_t>> units;
  sys::BitWriter out;
  write_scene_replace_header(out);
  out.write(0, 1);  // no PROTOs
  write_top_group_children(out);
  for (std::uint32_t id = 1; id <= 400; ++id) {
    out.write(0, 1);
    write_shape_face_set_coord(out);
    write_node_header(out, "SFCoordinateNode", "Coordinate", id, kCoordinateIdBits);
    out.write(0b01, 2);  // list mode, no field
    out.write(0b11, 2);  // end of IndexedFaceSet, Shape
  }
  out.write(0b11, 2);  // end of children, of Group
  out.write(0, 2);
  out.align();
  units.push_back(out.take());
  for (std::uint32_t i = 0; i < count; ++i) {
    out.write(0, 2);  // Insert
    out.write(3, 2);  // a ROUTE
    const bool def = kind != RouteCase::UnnamedInsert;
    out.write(def ? 1 : 0, 1);
    if (def) out.write(i, kRouteIdBits);
    out.write(def ? 0 : i % 400, kCoordinateIdBits);  // outNodeID - 1; Coordinate's one OUT and IN field: 0 bits
    out.write(def ? 0 : i / 400, kCoordinateIdBits);
    out.write(0, 1);
    out.align();
    units.push_back(out.take());
  }
  for (std::uint32_t i = 0; kind == RouteCase::DefInsertDelete && i < count; ++i) {
    out.write(1, 2);  // Delete
    out.write(3, 2);  // a ROUTE
    out.write(i, kRouteIdBits);
    out.write(0, 1);
    out.align();
    units.push_back(out.take());
  }
  return units;
}

void BM_RouteStream(benchmark::State& state, RouteCase kind) {
  const auto count = std::uint32_t(state.range(0));
  const auto units = route_stream(kind, count);
  sys::od::BifsConfig config;
  config.node_id_bits = kCoordinateIdBits;
  config.route_id_bits = kRouteIdBits;
  std::size_t routes = 0;
  for (auto _ : state) {
    bifs::SceneGraph graph;
    sys::ParseContext context;
    bifs::Decoder decoder(config, graph, context);
    for (std::uint32_t i = 0; i < units.size(); ++i) {
      if (!decoder.decode_access_unit(units[i], i + 1)) {
        state.SkipWithError("an AU did not decode");
        return;
      }
    }
    routes = graph.routes().size();
  }
  const std::size_t expected = kind == RouteCase::DefInsertDelete ? 0 : count;
  if (routes != expected) state.SkipWithError("the graph does not hold the routes expected");
  state.SetItemsProcessed(std::int64_t((units.size() - 1) * state.iterations()));
  state.counters["routes_at_end"] = double(routes);
}
BENCHMARK_CAPTURE(BM_RouteStream, def_insert, RouteCase::DefInsert)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RouteStream, def_insert_delete, RouteCase::DefInsertDelete)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RouteStream, unnamed_insert, RouteCase::UnnamedInsert)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);

BENCHMARK_CAPTURE(BM_LongStream, field_replace, false)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LongStream, proto_insert_instance_delete, true)->Arg(10'000)->Arg(100'000)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (const char* corpus = std::getenv("M4FACE_CORPUS")) {
    for (const CorpusScene& scene : largest_scenes(corpus)) {
      benchmark::RegisterBenchmark(("BM_DecodeCorpusScene/" + scene.name).c_str(), BM_DecodeCorpusScene, scene)
          ->Unit(benchmark::kMicrosecond);
    }
  } else {
    std::fputs("M4FACE_CORPUS is not set: the corpus scenes are left out\n", stderr);
  }
  benchmark::RegisterBenchmark("BM_DecodeMesh/quantized", BM_DecodeMesh, true)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_DecodeMesh/float", BM_DecodeMesh, false)->Unit(benchmark::kMillisecond);
  if (const char* mesh_file = std::getenv("M4FACE_BENCH_MESH_FILE")) write_mesh_file(mesh_file);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
