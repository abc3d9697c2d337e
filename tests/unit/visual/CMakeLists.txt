# visual unit tests.
m4face_add_test(fap_tables_tests fap_tables_test.cpp)
target_link_libraries(fap_tables_tests PRIVATE m4face::visual)
