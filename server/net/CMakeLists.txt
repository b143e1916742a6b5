# slabcast_net: slabcast-server's network side over libwebsockets (websocket /stream and HTTP on one
# port). The lws callback lives in one file, StreamServer.cpp.
pkg_check_modules(LWS REQUIRED IMPORTED_TARGET libwebsockets)
find_package(spdlog CONFIG REQUIRED)

# The protocol without the socket (SessionProtocol): no libwebsockets, so its unit tests need none.
add_library(slabcast_net_protocol STATIC LinkEstimator.cpp ServerConfig.cpp SessionProtocol.cpp)
add_library(slabcast::net_protocol ALIAS slabcast_net_protocol)
# Both libraries of this folder export its headers but the socket side's own.
set(net_private_headers StaticFiles.hpp Connection.hpp SocketProbe.hpp)
slabcast_export_headers(slabcast_net_protocol net PRIVATE ${net_private_headers})
target_link_libraries(slabcast_net_protocol
  PUBLIC slabcast::session slabcast::access
  PRIVATE slabcast_warnings)

add_library(slabcast_net STATIC
  SocketProbe.cpp
  StaticFiles.cpp
  StreamServer.cpp)
add_library(slabcast::net ALIAS slabcast_net)
slabcast_export_headers(slabcast_net net PRIVATE ${net_private_headers})
target_link_libraries(slabcast_net
  PUBLIC slabcast::net_protocol slabcast::session
  PRIVATE PkgConfig::LWS spdlog::spdlog slabcast_warnings)
