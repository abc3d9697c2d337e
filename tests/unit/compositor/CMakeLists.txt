# compositor unit tests: the offscreen backends (OSMesa on llvmpipe, null), the frame sinks, the
# tessellation of geometry nodes, the texture image loader, the scene renderer, the behaviour
# engine and the player.
m4face_add_test(offscreen_context_tests offscreen_context_test.cpp)
target_link_libraries(offscreen_context_tests PRIVATE m4face::compositor)

m4face_add_test(frame_sink_tests frame_sink_test.cpp)
target_link_libraries(frame_sink_tests PRIVATE m4face::compositor)

m4face_add_test(geometry_tests geometry_test.cpp)
target_link_libraries(geometry_tests PRIVATE m4face::compositor)

m4face_add_test(image_loader_tests image_loader_test.cpp)
target_link_libraries(image_loader_tests PRIVATE m4face::compositor)

m4face_add_test(renderer_tests renderer_test.cpp)
target_link_libraries(renderer_tests PRIVATE m4face::compositor)

m4face_add_test(behaviors_tests behaviors_test.cpp)
target_link_libraries(behaviors_tests PRIVATE m4face::compositor)

m4face_add_test(player_tests player_test.cpp)
target_link_libraries(player_tests PRIVATE m4face::compositor)

m4face_add_test(frame_renderer_tests frame_renderer_test.cpp)
target_link_libraries(frame_renderer_tests PRIVATE m4face::compositor m4face_sample_file)

m4face_add_test(face_links_tests face_links_test.cpp)
target_link_libraries(face_links_tests PRIVATE m4face::compositor)

m4face_add_test(face_player_tests face_player_test.cpp)
target_link_libraries(face_player_tests PRIVATE m4face::compositor m4face_sample_file)

m4face_add_test(face_render_tests face_render_test.cpp)
target_link_libraries(face_render_tests PRIVATE m4face::compositor)
