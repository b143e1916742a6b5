# How far an image is from a reference, in display counts: the one measurement slabcast-bench's
# quality table and the server's calibration of its interactive settings share.
add_library(slabcast_quality STATIC ImageError.cpp)
add_library(slabcast::quality ALIAS slabcast_quality)
slabcast_export_headers(slabcast_quality quality)
target_link_libraries(slabcast_quality
  PUBLIC slabcast::render slabcast::proto
  PRIVATE slabcast::oiio slabcast_warnings)
