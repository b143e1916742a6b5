# slabcast_encode: pair payload encoders (raw, zstd, zstd with a row-delta filter, PNG, JPEG) and the
# matching decoder that clients, tests and slabcast-load use.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

add_library(slabcast_encode STATIC
  ImageEncoder.cpp
  ImageDecoder.cpp)
add_library(slabcast::encode ALIAS slabcast_encode)
# The raw narrowing loop is worth vectorizing at -O2 too (GCC's default "very cheap" model declines it).
set_source_files_properties(ImageEncoder.cpp PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-fvect-cost-model=dynamic>")
target_include_directories(slabcast_encode PUBLIC ${CMAKE_SOURCE_DIR}/server)
target_link_libraries(slabcast_encode
  PUBLIC slabcast::proto
  PRIVATE slabcast::oiio PkgConfig::ZSTD slabcast_warnings)

# The measurement behind the default encodings (README.md).
find_package(CLI11 CONFIG REQUIRED)
add_executable(slabcast-encode-bench encode_bench.cpp)
target_link_libraries(slabcast-encode-bench PRIVATE slabcast::encode slabcast::render slabcast::volume CLI11::CLI11
                                                    slabcast_warnings)
