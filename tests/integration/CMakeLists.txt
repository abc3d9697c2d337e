m4face_add_test(corpus_systems_tests corpus_systems_test.cpp gpac_reports.cpp gpac_reports_test.cpp)
m4face_add_test(corpus_bifs_tests corpus_bifs_test.cpp)
m4face_add_test(corpus_face_api_tests corpus_face_api_test.cpp)
m4face_add_test(corpus_dump_tests corpus_dump_test.cpp)
add_dependencies(corpus_dump_tests m4face)
target_compile_definitions(corpus_dump_tests PRIVATE M4FACE_BINARY="$<TARGET_FILE:m4face>"
                           M4FACE_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
m4face_add_test(corpus_trace_tests corpus_trace_test.cpp)
add_dependencies(corpus_trace_tests m4face)
target_compile_definitions(corpus_trace_tests PRIVATE M4FACE_BINARY="$<TARGET_FILE:m4face>"
                           M4FACE_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
m4face_add_test(corpus_fap_tests corpus_fap_test.cpp)
m4face_add_test(corpus_fba_tests corpus_fba_test.cpp)
