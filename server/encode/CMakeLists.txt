# The measurement behind the default pair encodings (README.md). The encoders themselves live in the
# payload library (proto/payload), which both sides use; this bench renders with the server's
# renderers, so it lives here.
find_package(CLI11 CONFIG REQUIRED)
add_executable(slabcast-encode-bench encode_bench.cpp)
target_link_libraries(slabcast-encode-bench PRIVATE slabcast::payload slabcast::render slabcast::volume CLI11::CLI11
                                                    slabcast_warnings)
