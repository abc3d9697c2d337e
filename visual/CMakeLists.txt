add_library(m4face_visual STATIC
  fap/fap_table.cpp fap/feature_points.cpp fap/fapu.cpp fap/fap_frame.cpp fap/fap_file.cpp
  fba/arith_coder.cpp fba/fba_syntax.cpp fba/fba_decoder.cpp fba/fba_encoder.cpp fba/fap_completion.cpp
  fba/fba_reader.cpp fba/fap_evaluation.cpp
  face/fap_node.cpp)
add_library(m4face::visual ALIAS m4face_visual)
set_target_properties(m4face_visual PROPERTIES EXPORT_NAME visual OUTPUT_NAME m4face_visual
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(m4face_visual PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/m4face>)
target_link_libraries(m4face_visual PUBLIC m4face::bifs)
m4face_warnings(m4face_visual)

install(TARGETS m4face_visual EXPORT m4faceTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/m4face/visual
        FILES_MATCHING PATTERN "*.hpp")
