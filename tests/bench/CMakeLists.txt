# Benchmarks and accuracy reports (not tests: they print tables and assert nothing).
add_executable(slabcast-gl-bench GlBench.cpp BenchCommon.hpp)
target_link_libraries(slabcast-gl-bench PRIVATE slabcast::app slabcast::render slabcast::volume slabcast_warnings)

add_executable(slabcast-accuracy-bench AccuracyBench.cpp BenchCommon.hpp)
target_link_libraries(slabcast-accuracy-bench PRIVATE slabcast::app slabcast::render slabcast::volume slabcast_warnings)
target_compile_definitions(slabcast-accuracy-bench PRIVATE SLABCAST_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data")
