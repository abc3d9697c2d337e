# One libFuzzer target per parser entry point (the `fuzzers` target of the sanitize build, run by
# .ci/run).
foreach(target mp4 od sl bifs fap fba geometry text_scene face_model)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  m4face_warnings(fuzz_${target})
endforeach()
foreach(target mp4 od sl bifs fap fba geometry)
  target_link_libraries(fuzz_${target} PRIVATE m4face::m4face)
endforeach()
# The scene text reader needs the BIFS library only; the face model reader the visual one.
target_link_libraries(fuzz_face_model PRIVATE m4face::visual)
target_link_libraries(fuzz_text_scene PRIVATE m4face::bifs)
add_executable(fuzz_image fuzz_image.cpp)
target_link_libraries(fuzz_image PRIVATE m4face::compositor)
target_link_options(fuzz_image PRIVATE -fsanitize=fuzzer)
m4face_warnings(fuzz_image)
add_custom_target(fuzzers)
add_dependencies(fuzzers fuzz_mp4 fuzz_od fuzz_sl fuzz_bifs fuzz_fap fuzz_fba fuzz_geometry fuzz_text_scene fuzz_face_model
                 fuzz_image)
