# Installs m4face into a scratch prefix and builds a separate project against find_package(m4face).
add_test(NAME cmake_package_consumer
         COMMAND ${CMAKE_COMMAND} -DM4FACE_BUILD_DIR=${PROJECT_BINARY_DIR} -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/project
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(cmake_package_consumer PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
