// The demultiplexer: decoding order across tracks, seeking, ES_ID mapping and OD resolution.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>

#include "apps/sample/sample_file.hpp"
#include "systems/demux/demuxer.hpp"
#include "systems/demux/od_table.hpp"
#include "systems/demux/report.hpp"

namespace m4f::systems::demux {
namespace {

class DemuxerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = (std::filesystem::temp_directory_path() / ("m4face-demux-" + std::to_string(::getpid()) + ".mp4")).string();
    sample::SampleFileOptions options;
    options.extra_samples = 3;
    ASSERT_TRUE(sample::write_sample_file(path_, options));
  }
  void TearDown() override { std::filesystem::remove(path_); }
  std::string path_;
};

TEST_F(DemuxerTest, StreamsAndRootDescriptor) {
  auto demuxer = Demuxer::open_file(path_);
  ASSERT_TRUE(demuxer) << demuxer.error().describe();
  ASSERT_EQ(demuxer->streams().size(), 3u);
  EXPECT_TRUE(demuxer->streams()[0].in_root_od);
  EXPECT_TRUE(demuxer->streams()[1].in_root_od);
  EXPECT_FALSE(demuxer->streams()[2].in_root_od);
  const StreamInfo* od_stream = demuxer->stream_by_es_id(2);
  ASSERT_NE(od_stream, nullptr);
  EXPECT_EQ(od_stream->esd.ocr_es_id, 1);
  EXPECT_EQ(od_stream->esd.sl_config.timestamp_resolution, 1000u);
  EXPECT_TRUE(od_stream->esd.sl_config.use_random_access_point);  // the OD track has non-sync samples
  EXPECT_FALSE(demuxer->stream_by_es_id(1)->esd.sl_config.use_random_access_point);
  const auto iod = demuxer->initial_object_descriptor();
  ASSERT_TRUE(iod);
  EXPECT_EQ(iod->tag, od::kInitialObjectDescriptorTag);
  ASSERT_EQ(iod->es_descriptors.size(), 2u);
  EXPECT_EQ(iod->es_descriptors[0].es_id, 1);
  EXPECT_EQ(iod->es_descriptors[1].es_id, 2);
}

TEST_F(DemuxerTest, AccessUnitsComeInDecodingOrder) {
  auto demuxer = Demuxer::open_file(path_);
  ASSERT_TRUE(demuxer);
  AccessUnit unit;
  double last = -1;
  std::map<std::uint32_t, unsigned> counts;
  while (true) {
    auto more = demuxer->next(unit);
    ASSERT_TRUE(more) << more.error().describe();
    if (!*more) break;
    EXPECT_GE(unit.dts_seconds(), last);
    last = unit.dts_seconds();
    ++counts[unit.es_id];
  }
  EXPECT_EQ(counts[1], 1u);
  EXPECT_EQ(counts[2], 4u);
  EXPECT_EQ(counts[3], 50u);
}

TEST_F(DemuxerTest, StreamsReadOneByOne) {
  auto demuxer = Demuxer::open_file(path_);
  ASSERT_TRUE(demuxer);
  EXPECT_EQ(demuxer->last_dts(2), 3000);  // OD AUs at 0, 1, 2, 3 s
  EXPECT_FALSE(demuxer->last_dts(99));
  AccessUnit unit;
  for (std::int64_t expected = 0; expected <= 3000; expected += 1000) {
    EXPECT_EQ(demuxer->next_dts(2), expected);
    auto more = demuxer->next_of(2, unit);
    ASSERT_TRUE(more && *more);
    EXPECT_EQ(unit.es_id, 2u);
    EXPECT_EQ(unit.dts, expected);
  }
  EXPECT_FALSE(demuxer->next_dts(2));
  auto more = demuxer->next_of(2, unit);
  ASSERT_TRUE(more);
  EXPECT_FALSE(*more);
  EXPECT_EQ(demuxer->next_dts(1), 0);  // the other streams have not moved
}

TEST_F(DemuxerTest, SeekGoesToTheLastRandomAccessPoint) {
  auto demuxer = Demuxer::open_file(path_);
  ASSERT_TRUE(demuxer);
  demuxer->select({3});
  demuxer->seek(1.5);  // visual samples at 25 Hz, sync every 25: sample 25 is the RAP at 1.0 s
  AccessUnit unit;
  auto more = demuxer->next(unit);
  ASSERT_TRUE(more && *more);
  EXPECT_EQ(unit.es_id, 3u);
  EXPECT_EQ(unit.index, 25u);
  EXPECT_TRUE(unit.random_access_point);
  EXPECT_DOUBLE_EQ(unit.dts_seconds(), 1.0);
  demuxer->select({2});
  demuxer->seek(2.5);  // OD AUs at 0,1,2,3 s; only the first is a RAP
  more = demuxer->next(unit);
  ASSERT_TRUE(more && *more);
  EXPECT_EQ(unit.index, 0u);
}

TEST_F(DemuxerTest, OdReferencesResolveToTrackDescriptors) {
  auto demuxer = Demuxer::open_file(path_);
  ASSERT_TRUE(demuxer);
  ParseContext context;
  auto report = build_report(*demuxer, context);
  ASSERT_TRUE(report) << report.error().describe();
  ASSERT_EQ(report->od_access_units.size(), 4u);
  const auto& first = report->od_access_units[0];
  ASSERT_TRUE(first.error.empty()) << first.error;
  ASSERT_EQ(first.commands.size(), 1u);
  const auto& update = std::get<od::ObjectDescriptorUpdate>(first.commands[0]);
  ASSERT_EQ(update.descriptors.size(), 1u);
  EXPECT_EQ(update.descriptors[0].od_id, 10);
  EXPECT_EQ(update.descriptors[0].tag, od::kObjectDescriptorTag);
  ASSERT_EQ(update.descriptors[0].es_descriptors.size(), 1u);
  EXPECT_EQ(update.descriptors[0].es_descriptors[0].es_id, 3);
  EXPECT_EQ(update.descriptors[0].es_descriptors[0].decoder_config.object_type_indication, 0x20);
  EXPECT_DOUBLE_EQ(report->od_access_units[3].dts_s, 3.0);
  const StreamReport& visual = report->streams[2];
  EXPECT_EQ(visual.sample_count, 50u);
  EXPECT_EQ(visual.total_bytes, 554u);  // the FBA planes of the talking face
  EXPECT_DOUBLE_EQ(visual.duration_s, 2.0);
  EXPECT_DOUBLE_EQ(visual.bitrate_bps, 2216.0);
  ASSERT_TRUE(visual.decoded_info);
  EXPECT_EQ(visual.decoded_info->kind, "VisualConfig");
  ASSERT_TRUE(report->streams[0].decoded_info);
  EXPECT_EQ(report->streams[0].decoded_info->kind, "BIFSConfig");
}

TEST_F(DemuxerTest, UnresolvableReferenceIsAnError) {
  auto demuxer = Demuxer::open_file(path_);
  ASSERT_TRUE(demuxer);
  od::ObjectDescriptor descriptor;
  descriptor.tag = od::kMp4OdTag;
  descriptor.od_id = 4;
  descriptor.es_id_refs = {9};
  auto resolved = demuxer->resolve_od_commands(*demuxer->stream_by_es_id(2), {od::ObjectDescriptorUpdate{{descriptor}}});
  ASSERT_FALSE(resolved);
  EXPECT_EQ(resolved.error().code, Errc::Invalid);
  EXPECT_NE(resolved.error().message.find("ES_ID_Ref 9"), std::string::npos);
}

}  // namespace
}  // namespace m4f::systems::demux

namespace m4f::systems::demux {
namespace {

TEST(OdTable, AppliesUpdatesAndRemovals) {
  od::EsDescriptor face;
  face.es_id = 30;
  od::EsDescriptor voice;
  voice.es_id = 31;
  od::ObjectDescriptor descriptor;
  descriptor.od_id = 10;
  descriptor.es_descriptors = {face};
  OdTable table;
  const std::vector<od::Command> first = {od::ObjectDescriptorUpdate{{descriptor}}, od::EsDescriptorUpdate{10, {voice}, {}}};
  table.apply(first);
  EXPECT_EQ(table.stream_ids(10), (std::vector<std::uint16_t>{30, 31}));
  const std::vector<od::Command> second = {od::EsDescriptorRemove{10, {30}, false}};
  table.apply(second);
  EXPECT_EQ(table.stream_ids(10), (std::vector<std::uint16_t>{31}));
  const std::vector<od::Command> third = {od::ObjectDescriptorRemove{{10}}};
  table.apply(third);
  EXPECT_EQ(table.find(10), nullptr);
  EXPECT_TRUE(table.stream_ids(10).empty());
}

}  // namespace
}  // namespace m4f::systems::demux
