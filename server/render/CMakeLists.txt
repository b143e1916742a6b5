# slabcast_render: the Renderer interface and its implementations (float64 reference, GL).
add_library(slabcast_render STATIC
  ReferenceRenderer.cpp)
add_library(slabcast::render ALIAS slabcast_render)
target_include_directories(slabcast_render PUBLIC ${CMAKE_SOURCE_DIR}/server)
target_link_libraries(slabcast_render PUBLIC slabcast::proto slabcast::volume Threads::Threads PRIVATE slabcast_warnings)
