# visual unit tests; the .fap fixtures they read sit beside them.
m4face_add_test(fap_tables_tests fap_tables_test.cpp)
target_link_libraries(fap_tables_tests PRIVATE m4face::visual)

m4face_add_test(fap_file_tests fap_file_test.cpp)
target_link_libraries(fap_file_tests PRIVATE m4face::visual)
# For a binary started by hand, without the M4FACE_SOURCE_DIR that ctest sets.
target_compile_definitions(fap_file_tests PRIVATE M4FACE_VISUAL_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}")

m4face_add_test(fba_bitstream_tests fba_bitstream_test.cpp)
target_link_libraries(fba_bitstream_tests PRIVATE m4face::visual)

m4face_add_test(fba_round_trip_tests fba_round_trip_test.cpp)
target_link_libraries(fba_round_trip_tests PRIVATE m4face::visual)

m4face_add_test(fap_evaluation_tests fap_evaluation_test.cpp)
target_link_libraries(fap_evaluation_tests PRIVATE m4face::visual)

m4face_add_test(fap_node_tests fap_node_test.cpp)
target_link_libraries(fap_node_tests PRIVATE m4face::visual)

m4face_add_test(face_model_tests face_model_test.cpp)
target_link_libraries(face_model_tests PRIVATE m4face::visual)
target_compile_definitions(face_model_tests PRIVATE M4FACE_FACE_MODEL_GLB="${PROJECT_BINARY_DIR}/visual/assets/default_face.glb")

m4face_add_test(fap_interpretation_tests fap_interpretation_test.cpp)
target_link_libraries(fap_interpretation_tests PRIVATE m4face::visual)

m4face_add_test(face_export_tests face_export_test.cpp)
target_link_libraries(face_export_tests PRIVATE m4face::visual nlohmann_json::nlohmann_json)
target_include_directories(face_export_tests PRIVATE ${M4FACE_TINYGLTF_INCLUDE_DIR})
# The same tinygltf configuration as the library, which compiles its implementation.
target_compile_definitions(face_export_tests PRIVATE TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE
                                                     TINYGLTF_NO_EXTERNAL_IMAGE TINYGLTF_NO_FS)
