m4face_add_test(systems_unit_tests
  bit_io_test.cpp
  descriptors_test.cpp
  od_commands_test.cpp
  bifs_config_test.cpp
  sl_packet_test.cpp
  mp4_round_trip_test.cpp
  demuxer_test.cpp)
