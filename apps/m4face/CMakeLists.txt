add_executable(m4face main.cpp info_command.cpp scene_command.cpp descriptor_json.cpp descriptor_bt.cpp
  fap_command.cpp svg_chart.cpp render_command.cpp frame_output.cpp face_command.cpp)
target_link_libraries(m4face PRIVATE m4face::m4face CLI11::CLI11 nlohmann_json::nlohmann_json)
m4face_warnings(m4face)
install(TARGETS m4face RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
