# slabcast_access: who may use a server and the record of who did: the named token table
# (--token-file), the audit log (--audit-log) and the peer address it names. No libwebsockets, so the
# session protocol and its unit tests use it without a socket.
add_library(slabcast_access STATIC
  AuditLog.cpp
  PeerAddress.cpp
  TokenTable.cpp)
add_library(slabcast::access ALIAS slabcast_access)
slabcast_export_headers(slabcast_access access)
target_link_libraries(slabcast_access
  PUBLIC slabcast::proto nlohmann_json::nlohmann_json
  PRIVATE slabcast_warnings)
