# slabcast_app: the render command line (slabcast-render) as a library plus a thin main.
find_package(CLI11 CONFIG QUIET)

add_library(slabcast_app STATIC
  Benchmark.cpp
  ImageFiles.cpp
  RenderCommand.cpp)
add_library(slabcast::app ALIAS slabcast_app)
slabcast_export_headers(slabcast_app app-render PRIVATE ImageFiles.hpp)
target_link_libraries(slabcast_app
  PUBLIC slabcast::render slabcast::volume slabcast::proto slabcast::payload
  PRIVATE $<TARGET_NAME_IF_EXISTS:CLI11::CLI11> slabcast_warnings)

add_executable(slabcast-render render_main.cpp)
target_link_libraries(slabcast-render PRIVATE slabcast::app slabcast_warnings)
