# compositor unit tests: the offscreen backends (OSMesa on llvmpipe, null).
m4face_add_test(offscreen_context_tests offscreen_context_test.cpp)
target_link_libraries(offscreen_context_tests PRIVATE m4face::compositor)
