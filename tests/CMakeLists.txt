# One executable per test file, labelled (unit, protocol, render, integration, e2e, gpu).
# CI runs everything but the gpu label. Every test has a timeout.
find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# gtest_main, except that a suite whose every test skipped exits 77 (support/SkipAwareMain.cpp).
add_library(slabcast_test_main STATIC support/SkipAwareMain.cpp)
target_link_libraries(slabcast_test_main PUBLIC GTest::gtest PRIVATE slabcast_warnings)

# slabcast_add_gtest(<name> SOURCES ... LIBS ... LABELS ... [TIMEOUT s])
function(slabcast_add_gtest name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  math(EXPR T_TIMEOUT "${T_TIMEOUT} * ${SLABCAST_SANITIZE_TIMEOUT_FACTOR}")  # cmake/Sanitizers.cmake
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} slabcast_test_main slabcast_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
  target_compile_definitions(${name} PRIVATE SLABCAST_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data"
                                             SLABCAST_BINARY_DIR="${CMAKE_BINARY_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT} SKIP_RETURN_CODE 77)
endfunction()

add_subdirectory(support)
add_subdirectory(volume)
add_subdirectory(render)
add_subdirectory(app)
add_subdirectory(access)
add_subdirectory(session)
add_subdirectory(bench)
add_subdirectory(protocol)
add_subdirectory(integration)
add_subdirectory(connection)
add_subdirectory(client)
add_subdirectory(e2e)
add_subdirectory(gpu)
add_subdirectory(deploy)

# Formatting: the C++ files changed since the merge base with main (every tracked one on main or in a
# clone without its history) are clang-formatted (skipped, exit 77, without clang-format-14).
add_test(NAME FormatCheck COMMAND ${CMAKE_SOURCE_DIR}/tests/support/check-format.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(FormatCheck PROPERTIES LABELS "unit;static" TIMEOUT 120 SKIP_RETURN_CODE 77)
# No translation unit has server/ (or the source root) on its include path: each library exports its
# own public headers (cmake/ExportHeaders.cmake).
# Each row of the stability table names tests, and each named test is built (STABILITY.md says which
# suite runs them; ctest runs them).
add_test(NAME StabilityTableNamesTests
         COMMAND ${CMAKE_SOURCE_DIR}/tests/support/check-stability-tests.sh
                 ${CMAKE_SOURCE_DIR}/server/render/STABILITY.md ${CMAKE_BINARY_DIR})
set_tests_properties(StabilityTableNamesTests PROPERTIES LABELS "unit;static" TIMEOUT 120)
add_test(NAME IncludePathsCheck
         COMMAND ${CMAKE_SOURCE_DIR}/tests/support/check-include-paths.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(IncludePathsCheck PROPERTIES LABELS "unit;static" TIMEOUT 60)
