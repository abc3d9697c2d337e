// The GPAC-report readers on small hand-written inputs with the quirks of GPAC's output.
#include <gtest/gtest.h>

#include "tests/integration/gpac_reports.hpp"

namespace m4f::test {
namespace {

TEST(GpacReports, TokenizerKeepsEscapedQuotesInsideStrings) {
  const auto tokens = tokenize_bt("string [\"a \\\"b\\\"\" \"c\\\\\" d\"]\nX.children[0]");
  ASSERT_EQ(tokens.size(), 9u);
  EXPECT_EQ(tokens[2].kind, BtToken::Kind::String);
  EXPECT_EQ(tokens[2].text, "a \"b\"");
  EXPECT_EQ(tokens[3].text, "c\\\" d");  // GPAC writes `\\"` for a backslash before a quote
  EXPECT_EQ(tokens[5].text, "X.children");
  EXPECT_EQ(tokens[5].line, 2u);
  EXPECT_EQ(tokens[5].column, 0u);
}

TEST(GpacReports, DumpDefaultsLeftOpenDescriptorsAndMissingBlockBrace) {
  const char* dump = R"(InitialObjectDescriptor {
 objectDescriptorID 1
 ODProfileLevelIndication 254
 esDescr [
  ES_Descriptor {
   ES_ID 2
   decConfigDescr DecoderConfigDescriptor {
    objectTypeIndication 1
    streamType 3
    decSpecificInfo BIFSConfig {
     nodeIDbits 3
     isCommandStream true
     pixelWidth 400
     pixelHeight 300
    }
   }
   slConfigDescr SLConfigDescriptor {
    timeStampResolution 1000
   }
   langDescr DefaultDescriptor {
  }
 ]
}

RAP AT 0 {
  UPDATE OD [
   ObjectDescriptor {
    objectDescriptorID 10
    esDescr [
     ES_Descriptor {
      ES_ID 20
      decConfigDescr DecoderConfigDescriptor {
       objectTypeIndication 108
       decSpecificInfo DecoderSpecificInfo {
        info %00%14
       }
      }
      ociDescr [
       DefaultDescriptor {
       DefaultDescriptor {
        data 
      ]
     }
    ]
   }
  ]

AT 400 {
  INSERT AT OG.children[0] Group { children [] }
  REMOVE ESD FROM 10 [20 21]
}

AT 600 IN 3 {
   UPDATE ESD in 10
     esDescr [
      ES_Descriptor {
       ES_ID 30
       decConfigDescr DecoderConfigDescriptor {
        objectTypeIndication 109
       }
      }
     ]

}
)";
  const auto parsed = parse_bt_dump(dump);
  ASSERT_TRUE(parsed) << parsed.error().describe();
  ASSERT_TRUE(parsed->iod);
  EXPECT_EQ(parsed->iod->od_pl, 254);
  EXPECT_EQ(parsed->iod->scene_pl, 0);  // omitted: 0
  ASSERT_EQ(parsed->iod->es_descriptors.size(), 1u);
  const GpacEsDescriptor& scene = parsed->iod->es_descriptors[0];
  EXPECT_EQ(scene.buffer_size_db, 0u);
  EXPECT_FALSE(scene.sl_config.use_random_access_point);
  EXPECT_EQ(scene.sl_config.timestamp_resolution, 1000u);
  ASSERT_TRUE(scene.decoder_specific_info);
  EXPECT_EQ(scene.decoder_specific_info->bifs.node_id_bits, 3u);
  EXPECT_FALSE(scene.decoder_specific_info->bifs.pixel_metric);
  EXPECT_EQ(scene.decoder_specific_info->bifs.pixel_height, 300u);

  ASSERT_EQ(parsed->od_commands.size(), 3u);
  const GpacOdCommand& update = parsed->od_commands[0];
  EXPECT_EQ(update.kind, GpacOdCommand::Kind::ObjectDescriptorUpdate);
  EXPECT_TRUE(update.random_access);
  ASSERT_EQ(update.descriptors.size(), 1u);
  ASSERT_EQ(update.descriptors[0].es_descriptors.size(), 1u);
  const GpacEsDescriptor& image = update.descriptors[0].es_descriptors[0];
  ASSERT_TRUE(image.decoder_specific_info);
  EXPECT_EQ(image.decoder_specific_info->bytes, (std::vector<std::uint8_t>{0x00, 0x14}));

  const GpacOdCommand& remove = parsed->od_commands[1];
  EXPECT_EQ(remove.kind, GpacOdCommand::Kind::EsDescriptorRemove);
  EXPECT_EQ(remove.time, 400u);
  EXPECT_FALSE(remove.random_access);
  EXPECT_EQ(remove.od_id, 10);
  EXPECT_EQ(remove.ids, (std::vector<std::uint16_t>{20, 21}));

  const GpacOdCommand& es_update = parsed->od_commands[2];
  EXPECT_EQ(es_update.kind, GpacOdCommand::Kind::EsDescriptorUpdate);
  EXPECT_EQ(es_update.stream_es_id, 3u);
  ASSERT_EQ(es_update.es_descriptors.size(), 1u);
  EXPECT_EQ(es_update.es_descriptors[0].object_type_indication, 109);
}

TEST(GpacReports, Mp4Info) {
  const char* text = "# Movie Info - 2 tracks - TimeScale 600\n"
                     "File has root IOD (95 bytes)\n"
                     "Scene PL 0xfe - Graphics PL 0x01 - OD PL 0x01\n"
                     "Visual PL: Advanced Simple Profile @ Level 5 (0xf5)\n"
                     "Audio PL: ISO Reserved (0x00) (0x00)\n"
                     "\n"
                     "# Track 1 Info - ID 1 - TimeScale 1000\n"
                     "Track is present in Root OD\n"
                     "Media Samples: 3\n"
                     "Media Type: sdsm:mp4s\n"
                     "\tMPEG-4 Config: SceneDescription Stream - ObjectTypeIndication 0x02\n"
                     "# Track 2 Info - ID 20 - TimeScale 4000000\n"
                     "Media Samples: 173 - CFR 25/sec\n"
                     "Media Type: vide:avc1\n";
  const auto info = parse_mp4info(text);
  ASSERT_TRUE(info) << info.error().describe();
  EXPECT_EQ(info->track_count, 2u);
  EXPECT_EQ(info->scene_pl, 0xFE);
  EXPECT_EQ(info->visual_pl, 0xF5);
  EXPECT_EQ(info->audio_pl, 0x00);
  ASSERT_EQ(info->tracks.size(), 2u);
  EXPECT_TRUE(info->tracks[0].in_root_od);
  EXPECT_EQ(info->tracks[0].object_type_indication, 0x02);
  EXPECT_EQ(stream_type_from_gpac_name(*info->tracks[0].stream_type_name), 3);
  EXPECT_EQ(info->tracks[1].track_id, 20u);
  EXPECT_EQ(info->tracks[1].sample_count, 173u);
  EXPECT_EQ(info->tracks[1].sample_entry, "avc1");
  EXPECT_FALSE(info->tracks[1].in_root_od);
  EXPECT_FALSE(info->tracks[1].object_type_indication);
}

}  // namespace
}  // namespace m4f::test
