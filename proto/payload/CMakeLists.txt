# slabcast_payload: what travels in a pair frame and what either side makes of it. The grey images and
# stereo pairs, the payload encoders (raw, zstd, zstd with a row-delta filter, PNG, JPEG, JPEG-LS) and the
# matching decoder, the H.264 stream's encoder (x264) and decoder (libavcodec, which also decodes the
# bench's VP9), and the one atomic image file writer. The server encodes with it; the clients,
# slabcast-load and the tests decode with it.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
# The h264 interactive stream: libx264 encodes (server, bench), libavcodec decodes (clients, tests).
pkg_check_modules(X264 REQUIRED IMPORTED_TARGET x264)
pkg_check_modules(AVCODEC REQUIRED IMPORTED_TARGET libavcodec libavutil)
# jpeg_ls finals (slow links): CharLS encodes (server) and decodes (clients, tests).
pkg_check_modules(CHARLS REQUIRED IMPORTED_TARGET charls)

add_library(slabcast_payload STATIC
  src/ImageDecoder.cpp
  src/ImageEncoder.cpp
  src/ImageFileWriter.cpp
  src/JpegLsCodec.cpp
  src/OiioWarmUp.cpp
  src/SideBySideLuma.cpp
  src/VideoDecoder.cpp
  src/VideoEncoder.cpp)
add_library(slabcast::payload ALIAS slabcast_payload)
# The raw narrowing loop is worth vectorizing at -O2 too (GCC's default "very cheap" model declines it).
set_source_files_properties(src/ImageEncoder.cpp PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU>:-fvect-cost-model=dynamic>")
target_include_directories(slabcast_payload PUBLIC include)
target_link_libraries(slabcast_payload
  PUBLIC slabcast::proto
  PRIVATE slabcast::oiio PkgConfig::ZSTD PkgConfig::X264 PkgConfig::AVCODEC PkgConfig::CHARLS slabcast_warnings)

# slabcast_payload_vp9: the VP9 stream's encoder (libvpx, realtime), measured beside h264 by
# slabcast-bench video --codecs h264,vp9 (EncodeBench.md). Not a protocol encoding: only the bench and
# the tests link it, so the server does not need libvpx.
pkg_check_modules(VPX REQUIRED IMPORTED_TARGET vpx)
add_library(slabcast_payload_vp9 STATIC src/Vp9Encoder.cpp)
add_library(slabcast::payload_vp9 ALIAS slabcast_payload_vp9)
target_link_libraries(slabcast_payload_vp9
  PUBLIC slabcast::payload
  PRIVATE PkgConfig::VPX slabcast_warnings)
