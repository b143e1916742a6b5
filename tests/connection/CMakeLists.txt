# The clients' connection library (client/connection): its pure parts as unit tests, its context and
# timers without a server, and its websocket and HTTP fetch against a real slabcast-server on
# 127.0.0.1 (tests/support's ServerProcess: --port 0 and the readiness line).
slabcast_add_gtest(ServerAddressTest SOURCES ServerAddressTest.cpp LIBS slabcast::connection LABELS unit TIMEOUT 60)
slabcast_add_gtest(PairDecoderTest SOURCES PairDecoderTest.cpp LIBS slabcast::connection LABELS unit TIMEOUT 60)
slabcast_add_gtest(ClientContextTest SOURCES ClientContextTest.cpp LIBS slabcast::connection LABELS unit TIMEOUT 60)

slabcast_add_gtest(WebSocketConnectionTest SOURCES WebSocketConnectionTest.cpp
  LIBS slabcast_test_net slabcast::connection nlohmann_json::nlohmann_json LABELS integration TIMEOUT 180)
add_dependencies(WebSocketConnectionTest slabcast-server)
slabcast_add_gtest(HttpFetchTest SOURCES HttpFetchTest.cpp LIBS slabcast_test_net slabcast::connection
  LABELS integration TIMEOUT 120)
add_dependencies(HttpFetchTest slabcast-server)
