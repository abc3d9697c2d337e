add_library(m4face_systems STATIC
  core/bit_reader.cpp core/bit_writer.cpp core/byte_source.cpp core/fourcc.cpp core/log.cpp
  core/parse_context.cpp core/precondition.cpp core/result.cpp
  od/bifs_config.cpp od/commands.cpp od/decoder_specific_info.cpp od/descriptors.cpp od/ui_config.cpp
  sl/sl_packet.cpp
  mp4/mp4_reader.cpp mp4/mp4_writer.cpp
  demux/demuxer.cpp demux/od_table.cpp demux/report.cpp)
add_library(m4face::systems ALIAS m4face_systems)
set_target_properties(m4face_systems PROPERTIES EXPORT_NAME systems OUTPUT_NAME m4face_systems
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(m4face_systems PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/m4face>)
target_link_libraries(m4face_systems PUBLIC fmt::fmt)
m4face_warnings(m4face_systems)

add_library(m4face_all INTERFACE)
add_library(m4face::m4face ALIAS m4face_all)
set_target_properties(m4face_all PROPERTIES EXPORT_NAME m4face)
target_link_libraries(m4face_all INTERFACE m4face_systems)

install(TARGETS m4face_systems m4face_all EXPORT m4faceTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/m4face/systems
        FILES_MATCHING PATTERN "*.hpp")
