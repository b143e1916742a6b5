# slabcast-bench: quality (every knob's error and speed, the measured front), paper (the reference
# paper's tables and pre-render figure), scale (cost against N, image and volume size), encode (each
# pair encoding's size and speed), video (the h264 stream's settings, VP9 beside it) and render (slabcast-render --bench). A library of
# its parts, so tests can reach ImageError and ParetoFront, plus a thin main.
find_package(CLI11 CONFIG QUIET)
# encode's zstd rows at other levels than the payload library's 1.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

add_library(slabcast_bench STATIC
  BenchRenderers.cpp
  BenchSteps.cpp
  EncodeBench.cpp
  EncodeCandidates.cpp
  Gnuplot.cpp
  PairSetting.cpp
  PaperBench.cpp
  ParetoFront.cpp
  QualityBench.cpp
  QualityResults.cpp
  ScaleBench.cpp
  SkipBench.cpp
  RaySkipShare.cpp
  VerifyPairsBench.cpp
  VideoBench.cpp
  VideoDrag.cpp)
add_library(slabcast::bench ALIAS slabcast_bench)
target_include_directories(slabcast_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(slabcast_bench
  PUBLIC slabcast::render slabcast::volume slabcast::proto slabcast::quality
  PRIVATE slabcast::app slabcast::payload slabcast::payload_vp9 slabcast::oiio PkgConfig::ZSTD slabcast_warnings)

add_executable(slabcast-bench bench_main.cpp)
target_link_libraries(slabcast-bench PRIVATE slabcast::bench slabcast::app $<TARGET_NAME_IF_EXISTS:CLI11::CLI11> slabcast_warnings)
