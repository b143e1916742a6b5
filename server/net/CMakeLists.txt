# slabcast_net: slabcast-server's network side over libwebsockets (websocket /stream and HTTP on one
# port). The lws callback lives in one file, StreamServer.cpp.
pkg_check_modules(LWS REQUIRED IMPORTED_TARGET libwebsockets)
find_package(spdlog CONFIG REQUIRED)

add_library(slabcast_net STATIC
  StaticFiles.cpp
  StreamServer.cpp)
add_library(slabcast::net ALIAS slabcast_net)
slabcast_export_headers(slabcast_net net)
target_link_libraries(slabcast_net
  PUBLIC slabcast::session
  PRIVATE PkgConfig::LWS spdlog::spdlog slabcast_warnings)
