# slabcast-load: the load tester (a library for its script, runner and report, and a thin main).
find_package(CLI11 CONFIG REQUIRED)

add_library(slabcast_load STATIC LoadScript.cpp LoadReport.cpp LoadRunner.cpp MetricsScrape.cpp RawWebSocket.cpp
                                 SoakRunner.cpp)
add_library(slabcast::load ALIAS slabcast_load)
target_include_directories(slabcast_load PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(slabcast_load
  PUBLIC slabcast::proto nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE slabcast::connection slabcast_warnings)

add_executable(slabcast-load main.cpp)
target_link_libraries(slabcast-load PRIVATE slabcast::load CLI11::CLI11 slabcast_warnings)
