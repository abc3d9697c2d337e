# Installs m4face into a scratch prefix and builds a separate project against find_package(m4face).
# A sanitized m4face needs a sanitized consumer to link.
set(consumer_flags "")
if(M4FACE_SANITIZE)
  set(consumer_flags "-fsanitize=address,undefined")
endif()
add_test(NAME cmake_package_consumer
         COMMAND ${CMAKE_COMMAND} -DM4FACE_BUILD_DIR=${PROJECT_BINARY_DIR} -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/project
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
                 "-DCONSUMER_FLAGS=${consumer_flags}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(cmake_package_consumer PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
