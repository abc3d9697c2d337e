add_library(m4face_visual STATIC
  fap/fap_table.cpp fap/feature_points.cpp fap/fapu.cpp fap/fap_frame.cpp fap/fap_file.cpp
  fba/arith_coder.cpp fba/fba_syntax.cpp fba/fba_decoder.cpp fba/fba_encoder.cpp fba/fap_completion.cpp
  fba/fba_reader.cpp fba/fap_evaluation.cpp
  face/face_model.cpp face/default_model.cpp ${CMAKE_CURRENT_BINARY_DIR}/assets/default_face_glb.cpp
  face/mesh_topology.cpp face/fap_interpretation.cpp face/face_expressions.cpp
  face/face_animator.cpp face/rendered_face.cpp face/fap_source.cpp face/face_export.cpp face/fap_node.cpp)
add_library(m4face::visual ALIAS m4face_visual)
set_target_properties(m4face_visual PROPERTIES EXPORT_NAME visual OUTPUT_NAME m4face_visual
                      POSITION_INDEPENDENT_CODE ON)
target_include_directories(m4face_visual PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/m4face>)
target_include_directories(m4face_visual PRIVATE ${M4FACE_STB_INCLUDE_DIR} ${M4FACE_TINYGLTF_INCLUDE_DIR})
# nlohmann-json is header only: kept out of the installed link interface.
target_link_libraries(m4face_visual PUBLIC m4face::bifs glm::glm PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
m4face_warnings(m4face_visual)

# The default face model: the generator builds it from the canonical face mesh in assets/ at build
# time; its .glb is installed and its bytes are compiled into this library.
add_executable(m4face_face_model_generator assets/face_model_generator.cpp)
target_include_directories(m4face_face_model_generator PRIVATE ${M4FACE_STB_INCLUDE_DIR})
target_link_libraries(m4face_face_model_generator PRIVATE glm::glm nlohmann_json::nlohmann_json)
# Optimised in every build type, so that it runs in a second.
target_compile_options(m4face_face_model_generator PRIVATE -O2)
m4face_warnings(m4face_face_model_generator)
set(M4FACE_FACE_MODEL_GLB ${CMAKE_CURRENT_BINARY_DIR}/assets/default_face.glb)
add_custom_command(
  OUTPUT ${M4FACE_FACE_MODEL_GLB} ${CMAKE_CURRENT_BINARY_DIR}/assets/default_face_glb.cpp
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/assets
  COMMAND m4face_face_model_generator ${CMAKE_CURRENT_SOURCE_DIR}/assets/canonical_face_mesh.txt
          ${M4FACE_FACE_MODEL_GLB} ${CMAKE_CURRENT_BINARY_DIR}/assets/default_face_glb.cpp
  DEPENDS m4face_face_model_generator ${CMAKE_CURRENT_SOURCE_DIR}/assets/canonical_face_mesh.txt
  COMMENT "Building the default face model"
  VERBATIM)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/assets/default_face_glb.cpp PROPERTIES COMPILE_OPTIONS "-Wno-overlength-strings")
install(FILES ${M4FACE_FACE_MODEL_GLB} DESTINATION ${CMAKE_INSTALL_DATADIR}/m4face)
install(FILES assets/NOTICE DESTINATION ${CMAKE_INSTALL_DATADIR}/m4face)

install(TARGETS m4face_visual EXPORT m4faceTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/m4face/visual
        FILES_MATCHING PATTERN "*.hpp" PATTERN assets EXCLUDE)
