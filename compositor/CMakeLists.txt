add_library(m4face_compositor STATIC
  backend/gl_api.cpp backend/gl_program.cpp backend/offscreen_context.cpp backend/osmesa_context.cpp backend/null_context.cpp
  output/frame_sink.cpp output/file_output.cpp output/yuv.cpp output/png_sink.cpp output/y4m_sink.cpp
  output/raw_sink.cpp output/contact_sheet.cpp
  render/geometry.cpp render/image_loader.cpp render/gpu_mesh.cpp render/scene_shaders.cpp render/renderer.cpp
  player/behaviors.cpp player/scene_streams.cpp player/face_links.cpp player/fba_tracks.cpp player/player.cpp
  player/frame_renderer.cpp player/face_stage.cpp player/scene_faces.cpp)
add_library(m4face::compositor ALIAS m4face_compositor)
set_target_properties(m4face_compositor PROPERTIES EXPORT_NAME compositor OUTPUT_NAME m4face_compositor
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(m4face_compositor
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/m4face>
  PRIVATE ${M4FACE_STB_INCLUDE_DIR})
target_link_libraries(m4face_compositor PUBLIC m4face::visual glm::glm PRIVATE PkgConfig::OSMesa)
m4face_warnings(m4face_compositor)

install(TARGETS m4face_compositor EXPORT m4faceTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/m4face/compositor
        FILES_MATCHING PATTERN "*.hpp")
