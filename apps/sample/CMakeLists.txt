add_library(m4face_sample_file STATIC sample_file.cpp)
target_link_libraries(m4face_sample_file PUBLIC m4face::m4face)
m4face_warnings(m4face_sample_file)

add_executable(m4face-sample main.cpp)
target_link_libraries(m4face-sample PRIVATE m4face_sample_file)
m4face_warnings(m4face-sample)

set(M4FACE_DEMO_SAMPLE ${PROJECT_BINARY_DIR}/samples/face_demo.mp4 CACHE INTERNAL "")
add_custom_command(OUTPUT ${M4FACE_DEMO_SAMPLE}
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/samples
                   COMMAND m4face-sample ${M4FACE_DEMO_SAMPLE}
                   DEPENDS m4face-sample VERBATIM)
add_custom_target(demo_sample ALL DEPENDS ${M4FACE_DEMO_SAMPLE})
