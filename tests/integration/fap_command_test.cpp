// m4face fap encode|decode|stats|sweep, run as a user runs them, on a .fap file the test writes:
// raw and MP4 outputs decode alike, lossless coding is exact, out-of-range values stop the
// encoder unless clamped, a cut stream keeps its decoded frames, and the sweep writes its tables
// and plots. With the corpus, every .fap file goes through the commands.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "tests/support/command_run.hpp"
#include "tests/support/corpus.hpp"
#include "visual/fap/fap_file.hpp"

namespace m4f::test {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

class FapCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / fmt::format("m4face-fap-command-{}-{}", ::getpid(),
                                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  CommandRun run(const std::string& arguments) const { return run_command(M4FACE_BINARY, arguments, dir_ / "stderr.txt"); }

  // A talking mouth: open_jaw, the two midlips and the lip corners (left equal to right).
  std::string write_talking(const std::string& name, int frames, int jaw_amplitude = 300) const {
    std::string text = fmt::format("2.1 talking 25 {}\n", frames);
    std::string mask;
    for (int fap = 1; fap <= 68; ++fap) mask += fap >= 3 && fap <= 7 ? "1 " : "0 ";
    for (int t = 0; t < frames; ++t) {
      const double phase = 0.2 * t;
      const int corner = int(std::lround(80 * std::sin(phase)));
      text += mask + "\n";
      text += fmt::format("{} {} {} {} {} {}\n", t, int(std::lround(jaw_amplitude * std::sin(phase))), int(std::lround(-90 * std::cos(phase))),
                          int(std::lround(200 * std::sin(phase + 1))), corner, corner);
    }
    std::ofstream(path(name), std::ios::binary) << text;
    return path(name);
  }

  fs::path dir_;
};

std::vector<visual::FapFrame> frames_of(const std::string& file) {
  auto sequence = visual::read_fap_file(file);
  EXPECT_TRUE(sequence) << sequence.error().describe();
  return sequence ? sequence->frames : std::vector<visual::FapFrame>{};
}

TEST_F(FapCommand, HelpForEverySubcommand) {
  for (const char* sub : {"", " encode", " decode", " stats", " sweep"}) {
    const CommandRun help = run(fmt::format("fap{} --help", sub));
    EXPECT_EQ(help.status, 0) << sub;
    EXPECT_NE(help.out.find("Usage"), std::string::npos) << sub;
  }
  EXPECT_NE(run("fap").status, 0);
}

TEST_F(FapCommand, RawAndMp4OutputsDecodeToTheSameFile) {
  const std::string input = write_talking("talk.fap", 60);
  const CommandRun raw = run(fmt::format("fap encode {} -o {} --q 2", input, path("talk.fba")));
  ASSERT_EQ(raw.status, 0) << raw.err;
  EXPECT_NE(raw.err.find("60 frames"), std::string::npos) << raw.err;
  const CommandRun mp4 = run(fmt::format("fap encode {} -o {} --q 2 --json", input, path("talk.mp4")));
  ASSERT_EQ(mp4.status, 0) << mp4.err;
  const json stats = json::parse(mp4.out);
  EXPECT_EQ(stats["schema"], "m4face-fap-encode/1");
  EXPECT_EQ(stats["frames_in"], 60);
  EXPECT_GT(stats["bitrate_bps"].get<double>(), 0);
  ASSERT_EQ(run(fmt::format("fap decode {} -o {}", path("talk.fba"), path("from-raw.fap"))).status, 0);
  const CommandRun decoded = run(fmt::format("fap decode {} -o {}", path("talk.mp4"), path("from-mp4.fap")));
  ASSERT_EQ(decoded.status, 0) << decoded.err;
  EXPECT_EQ(file_text(path("from-raw.fap")), file_text(path("from-mp4.fap")));
  EXPECT_EQ(frames_of(path("from-raw.fap")).size(), 60u);

  // The same PSNR whether measured against the stream, its decoded .fap, or coded on the fly.
  const auto psnr_of = [&](const std::string& arguments) {
    const CommandRun r = run("fap stats " + input + " --json " + arguments);
    EXPECT_EQ(r.status, 0) << r.err;
    return json::parse(r.out)["psnr"]["psnr_db"].get<double>();
  };
  const double on_the_fly = psnr_of("--q 2");
  EXPECT_DOUBLE_EQ(psnr_of("--vs " + path("talk.mp4")), on_the_fly);
  EXPECT_DOUBLE_EQ(psnr_of("--vs " + path("from-raw.fap")), on_the_fly);
  EXPECT_GT(on_the_fly, 30);
  const CommandRun against_mp4 = run(fmt::format("fap stats {} --vs {} --json", input, path("talk.mp4")));
  EXPECT_DOUBLE_EQ(json::parse(against_mp4.out)["bitrate_bps"].get<double>(), stats["bitrate_bps"].get<double>());
}

TEST_F(FapCommand, LosslessCodingGivesTheInputBack) {
  const std::string input = write_talking("talk.fap", 40);
  ASSERT_EQ(run(fmt::format("fap encode {} -o {} --q 0", input, path("talk.fba"))).status, 0);
  ASSERT_EQ(run(fmt::format("fap decode {} -o {}", path("talk.fba"), path("back.fap"))).status, 0);
  const auto original = frames_of(input), back = frames_of(path("back.fap"));
  ASSERT_EQ(back.size(), original.size());
  for (std::size_t t = 0; t < original.size(); ++t) {
    for (int fap = 3; fap <= 7; ++fap) EXPECT_EQ(back[t].value(fap), original[t].value(fap)) << "frame " << t << " FAP " << fap;
  }
  const CommandRun stats = run("fap stats " + input + " --vs " + path("back.fap"));
  EXPECT_NE(stats.out.find("FAP PSNR: inf dB over 5 FAPs"), std::string::npos) << stats.out;
}

TEST_F(FapCommand, OutOfRangeStopsTheEncoderUnlessClamped) {
  const std::string input = write_talking("wide.fap", 10, 2500);  // open_jaw beyond ±1860 units
  const CommandRun refused = run(fmt::format("fap encode {} -o {} --q 0", input, path("wide.fba")));
  EXPECT_EQ(refused.status, 1);
  EXPECT_NE(refused.err.find("frame["), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("open_jaw"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(path("wide.fba")));
  const CommandRun clamped = run(fmt::format("fap encode {} -o {} --q 0 --clamp", input, path("wide.fba")));
  EXPECT_EQ(clamped.status, 0) << clamped.err;
  EXPECT_NE(clamped.err.find(" values clamped"), std::string::npos) << clamped.err;
  EXPECT_EQ(clamped.err.find("; 0 values clamped"), std::string::npos) << clamped.err;
}

TEST_F(FapCommand, ACutStreamKeepsItsDecodedFrames) {
  const std::string input = write_talking("talk.fap", 50);
  ASSERT_EQ(run(fmt::format("fap encode {} -o {}", input, path("talk.fba"))).status, 0);
  const std::string bytes = file_text(path("talk.fba"));
  std::ofstream(path("cut.fba"), std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  const CommandRun cut = run(fmt::format("fap decode {} -o {}", path("cut.fba"), path("cut.fap")));
  EXPECT_EQ(cut.status, 1);
  EXPECT_NE(cut.err.find("cut.fba: byte "), std::string::npos) << cut.err;
  EXPECT_NE(cut.err.find("plane["), std::string::npos) << cut.err;
  EXPECT_NE(cut.err.find("Truncated"), std::string::npos) << cut.err;
  EXPECT_NE(cut.err.find("kept the"), std::string::npos) << cut.err;
  const auto kept = frames_of(path("cut.fap"));
  EXPECT_GT(kept.size(), 10u);
  EXPECT_LT(kept.size(), 50u);
  const CommandRun missing = run("fap decode " + path("nothing.fba") + " -o " + path("x.fap"));
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.err.find("nothing.fba"), std::string::npos) << missing.err;
}

TEST_F(FapCommand, SweepWritesTablesAndPlots) {
  const std::string input = write_talking("talk.fap", 75);
  const CommandRun sweep = run(fmt::format("fap sweep {} -o {} --q-max 6 --json", input, path("out")));
  ASSERT_EQ(sweep.status, 0) << sweep.err;
  const json result = json::parse(sweep.out);
  ASSERT_EQ(result["sequences"].size(), 1u);
  const json& sequence = result["sequences"][0];
  ASSERT_EQ(sequence["quant"].size(), 6u);
  ASSERT_EQ(sequence["rates"].size(), 8u);  // 25, 12.5, 8.33, 6.25 Hz, without and with symmetry
  for (std::size_t q = 1; q < 6; ++q) {
    EXPECT_LT(sequence["quant"][q]["bitrate_bps"].get<double>(), sequence["quant"][q - 1]["bitrate_bps"].get<double>()) << q;
  }
  for (std::size_t r = 1; r < 4; ++r) {
    EXPECT_LT(sequence["rates"][r]["bitrate_bps"].get<double>(), sequence["rates"][r - 1]["bitrate_bps"].get<double>()) << r;
    EXPECT_GT(sequence["rates"][r]["saving_vs_full_rate_pct"].get<double>(), 0) << r;
  }
  // The corners are symmetric: the symmetry tool codes fewer bits at every rate.
  for (std::size_t r = 0; r < 4; ++r) {
    EXPECT_LT(sequence["rates"][r + 4]["bitrate_bps"].get<double>(), sequence["rates"][r]["bitrate_bps"].get<double>()) << r;
  }
  for (const char* name : {"bitrate-vs-quant.csv", "bitrate-vs-rate.csv", "bitrate-over-time.csv"}) {
    EXPECT_TRUE(fs::exists(dir_ / "out" / name)) << name;
  }
  const std::string quant_csv = file_text(dir_ / "out" / "bitrate-vs-quant.csv");
  EXPECT_EQ(std::count(quant_csv.begin(), quant_csv.end(), '\n'), 7);
  const std::string rate_csv = file_text(dir_ / "out" / "bitrate-vs-rate.csv");
  EXPECT_EQ(std::count(rate_csv.begin(), rate_csv.end(), '\n'), 9);
  for (const char* name : {"bitrate-vs-quant.svg", "psnr-vs-bitrate.svg", "bitrate-vs-rate.svg", "bitrate-over-time-talk.svg"}) {
    const std::string svg = file_text(dir_ / "out" / name);
    EXPECT_EQ(svg.rfind("<svg", 0), 0u) << name;
    EXPECT_NE(svg.find("<polyline"), std::string::npos) << name;
    EXPECT_NE(svg.find("</svg>"), std::string::npos) << name;
  }
  EXPECT_NE(run(fmt::format("fap sweep {} -o {} --rates 50", input, path("bad"))).status, 0);
}

TEST_F(FapCommand, EveryCorpusFileThroughTheCommands) {
  M4F_REQUIRE_CORPUS(root);
  unsigned passed = 0, failed = 0;
  for (const auto& entry : fs::recursive_directory_iterator(root / "fap")) {
    if (!entry.is_regular_file() || entry.path().extension() != ".fap") continue;
    const std::string name = fs::relative(entry.path(), root).string();
    const CommandRun encoded = run(fmt::format("fap encode '{}' -o {} --q 1", entry.path().string(), path("c.mp4")));
    const CommandRun decoded = run(fmt::format("fap decode {} -o {}", path("c.mp4"), path("c.fap")));
    const CommandRun stats = run(fmt::format("fap stats '{}' --vs {} --json", entry.path().string(), path("c.fap")));
    const bool ok = encoded.status == 0 && decoded.status == 0 && stats.status == 0 &&
                    frames_of(path("c.fap")).size() == frames_of(entry.path().string()).size();
    ok ? ++passed : ++failed;
    EXPECT_TRUE(ok) << name << ": " << encoded.err << decoded.err << stats.err;
  }
  std::cout << fmt::format("corpus fap commands: {} passed, {} failed\n", passed, failed);
  EXPECT_GT(passed, 0u);
}

}  // namespace
}  // namespace m4f::test
