cmake_minimum_required(VERSION 3.25)
project(m4face VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "MPEG-4 terminal for scenes with faces")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(M4FACE_BUILD_TESTS "Build the test suite" ON)
option(M4FACE_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(M4FACE_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(M4FACE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

include(GNUInstallDirs)
include(cmake/M4faceWarnings.cmake)
include(third_party/Dependencies.cmake)

# The fuzz targets run under the sanitizers, so one sanitized build serves both the tests and the
# fuzzers; every report is fatal, so libFuzzer sees undefined behaviour as a crash.
if(M4FACE_SANITIZE OR M4FACE_BUILD_FUZZERS)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(M4FACE_BUILD_FUZZERS)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

add_subdirectory(systems)
add_subdirectory(bifs)
add_subdirectory(visual)
add_subdirectory(compositor)
target_link_libraries(m4face_all INTERFACE m4face_bifs m4face_visual m4face_compositor)
add_subdirectory(apps/m4face)
add_subdirectory(apps/sample)

if(M4FACE_BUILD_TESTS OR M4FACE_BUILD_BENCHMARKS OR M4FACE_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The CMake package: find_package(m4face) gives m4face::systems, m4face::bifs, m4face::visual,
# m4face::compositor and m4face::m4face (all of them).
include(CMakePackageConfigHelpers)
install(EXPORT m4faceTargets NAMESPACE m4face:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/m4face)
configure_package_config_file(cmake/m4faceConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/m4faceConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/m4face)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/m4faceConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/m4faceConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/m4faceConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/m4face)
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/m4face)
