slabcast_add_gtest(RenderCommandTest SOURCES RenderCommandTest.cpp
  LIBS slabcast::render slabcast::volume slabcast::oiio nlohmann_json::nlohmann_json LABELS integration render)
add_dependencies(RenderCommandTest slabcast-render)
target_compile_definitions(RenderCommandTest PRIVATE SLABCAST_RENDER_EXE="$<TARGET_FILE:slabcast-render>")

slabcast_add_gtest(BenchCommandTest SOURCES BenchCommandTest.cpp
  LIBS slabcast::bench nlohmann_json::nlohmann_json LABELS integration render TIMEOUT 600)
add_dependencies(BenchCommandTest slabcast-bench)
target_compile_definitions(BenchCommandTest PRIVATE SLABCAST_BENCH_EXE="$<TARGET_FILE:slabcast-bench>")

