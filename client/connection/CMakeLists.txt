# slabcast_connection: the clients' one way into libwebsockets (client/connection/README.md). The
# websocket to slabcast-server (connect with subprotocol, token and origin, text and binary out,
# whole messages in, reconnection with proto::ReconnectBackoff), the HTTP GET of /metrics, the
# context with its service thread and timers, and the decoding of a received pair (StreamDecoder:
# one per connection, for the h264 stream). slabcast-view, slabcast-load and the integration tests'
# client link it; it links proto/ only.
pkg_check_modules(LWS REQUIRED IMPORTED_TARGET libwebsockets)

add_library(slabcast_connection STATIC
  src/ClientContext.cpp
  src/ClientTimer.cpp
  src/HttpFetch.cpp
  src/PairDecoder.cpp
  src/StreamDecoder.cpp
  src/ServerAddress.cpp
  src/ServiceThread.cpp
  src/WebSocketConnection.cpp)
add_library(slabcast::connection ALIAS slabcast_connection)
target_include_directories(slabcast_connection PUBLIC include PRIVATE src)
target_link_libraries(slabcast_connection
  PUBLIC slabcast::proto slabcast::payload Threads::Threads
  PRIVATE PkgConfig::LWS slabcast_warnings)
