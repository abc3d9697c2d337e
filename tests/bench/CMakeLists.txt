add_executable(systems_bench demux_bench.cpp)
target_link_libraries(systems_bench PRIVATE m4face::m4face benchmark::benchmark)
m4face_warnings(systems_bench)

add_executable(fba_bench fba_bench.cpp)
target_link_libraries(fba_bench PRIVATE m4face::m4face benchmark::benchmark)
m4face_warnings(fba_bench)

add_executable(bifs_bench bifs_bench.cpp)
target_link_libraries(bifs_bench PRIVATE m4face::m4face benchmark::benchmark)
m4face_warnings(bifs_bench)

add_executable(offscreen_bench offscreen_bench.cpp)
target_link_libraries(offscreen_bench PRIVATE m4face::compositor benchmark::benchmark)
m4face_warnings(offscreen_bench)

add_executable(geometry_bench geometry_bench.cpp)
target_link_libraries(geometry_bench PRIVATE m4face::compositor benchmark::benchmark)
m4face_warnings(geometry_bench)

add_executable(face_bench face_bench.cpp)
target_link_libraries(face_bench PRIVATE m4face::compositor benchmark::benchmark)
m4face_warnings(face_bench)
