# slabcast-server: the streaming server's command line and lifecycle (a library) and a thin main.
find_package(CLI11 CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
pkg_check_modules(LWS REQUIRED IMPORTED_TARGET libwebsockets)

add_library(slabcast_server_app STATIC ServerCommand.cpp)
add_library(slabcast::server_app ALIAS slabcast_server_app)
target_include_directories(slabcast_server_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(slabcast_server_app
  PUBLIC slabcast::net slabcast::session slabcast::render
  PRIVATE CLI11::CLI11 spdlog::spdlog PkgConfig::LWS slabcast_warnings)
target_compile_definitions(slabcast_server_app PRIVATE SLABCAST_DEFAULT_WEB_ROOT="${CMAKE_BINARY_DIR}/web")

add_executable(slabcast-server main.cpp)
target_link_libraries(slabcast-server PRIVATE slabcast::server_app slabcast_warnings)
