# SessionProtocol without a socket (no libwebsockets, no render service): admission, dispatch, the
# rate limit, hello and stats.
slabcast_add_gtest(SessionProtocolTest SOURCES SessionProtocolTest.cpp
  LIBS slabcast::net_protocol LABELS unit TIMEOUT 60)
# Named tokens, /metrics' bearer check and the audit lines of the protocol, without a socket.
slabcast_add_gtest(AccessProtocolTest SOURCES AccessProtocolTest.cpp
  LIBS slabcast::net_protocol LABELS unit TIMEOUT 60)
