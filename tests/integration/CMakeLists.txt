# Integration tests: the real slabcast-server process on 127.0.0.1, real libwebsockets clients (the
# clients' own connection library, client/connection), through tests/support's slabcast_test_net.
slabcast_add_gtest(StreamServerTest SOURCES StreamServerTest.cpp
  LIBS slabcast_test_net slabcast::payload slabcast::render slabcast::volume
  LABELS integration TIMEOUT 240)
add_dependencies(StreamServerTest slabcast-server slabcast-render)
target_compile_definitions(StreamServerTest PRIVATE SLABCAST_RENDER_PATH="$<TARGET_FILE:slabcast-render>")

slabcast_add_gtest(LoadToolTest SOURCES LoadToolTest.cpp LIBS slabcast_test_net LABELS integration TIMEOUT 180)
add_dependencies(LoadToolTest slabcast-server slabcast-load)

slabcast_add_gtest(AdaptiveQualityTest SOURCES AdaptiveQualityTest.cpp
  LIBS slabcast_test_net slabcast::payload slabcast::render slabcast::volume slabcast::session LABELS integration
  TIMEOUT 180)
add_dependencies(AdaptiveQualityTest slabcast-server)

slabcast_add_gtest(InteractiveKnobsTest SOURCES InteractiveKnobsTest.cpp
  LIBS slabcast_test_net slabcast::payload slabcast::render slabcast::volume LABELS integration TIMEOUT 180)
add_dependencies(InteractiveKnobsTest slabcast-server)

slabcast_add_gtest(RenderWorkersTest SOURCES RenderWorkersTest.cpp
  LIBS slabcast_test_net slabcast::payload slabcast::render slabcast::volume
  LABELS integration TIMEOUT 240)
add_dependencies(RenderWorkersTest slabcast-server slabcast-load)

# Faults against the real server: SIGTERM while streaming, catalogue files that vanish, a lost GL
# context and an encoder failure (SLABCAST_FAULTS, server/session/FaultInjection.hpp).
slabcast_add_gtest(FaultsTest SOURCES FaultsTest.cpp
  LIBS slabcast_test_net slabcast::payload slabcast::render slabcast::volume
  LABELS integration TIMEOUT 240)
add_dependencies(FaultsTest slabcast-server)

# Named tokens, /metrics behind them, and the audit log (its lines, an unwritable log, rotation under
# load, token files refused at start and on SIGHUP) against the real server.
slabcast_add_gtest(AuditTrailTest SOURCES AuditTrailTest.cpp
  LIBS slabcast_test_net slabcast::payload slabcast::render slabcast::volume
  LABELS integration TIMEOUT 180)
add_dependencies(AuditTrailTest slabcast-server)

# Every kind of reply the real server sends, against messages.json "messages.server".
slabcast_add_gtest(ServerRepliesMatchSchemaTest SOURCES ServerRepliesMatchSchemaTest.cpp
  LIBS slabcast_test_net slabcast::payload slabcast::render slabcast::volume
  LABELS integration protocol TIMEOUT 120)
add_dependencies(ServerRepliesMatchSchemaTest slabcast-server)
# The h264 interactive stream against the real server (issue 24 part 2).
slabcast_add_gtest(VideoStreamTest SOURCES VideoStreamTest.cpp
  LIBS slabcast_test_net slabcast::payload slabcast::render slabcast::volume LABELS integration TIMEOUT 180)
add_dependencies(VideoStreamTest slabcast-server)

# The link test (issue 24 part 4): the server in a network namespace behind a tbf rate of 2, 5 and
# 20 Mbit/s, a rotation drag through a delaying proxy; reports speed, asserts a bounded queue. Root
# only (77 elsewhere).
slabcast_add_gtest(LinkTest SOURCES LinkTest.cpp LIBS slabcast_test_net slabcast_quality LABELS integration TIMEOUT 240)
add_dependencies(LinkTest slabcast-server)

# The soak: slabcast-load --soak against the real server (60 s; client/load/README.md has a
# 20-minute run). Label integration: it needs no GPU, only the loopback.
slabcast_add_gtest(SoakTest SOURCES SoakTest.cpp LIBS slabcast_test_net LABELS integration TIMEOUT 300)
add_dependencies(SoakTest slabcast-server slabcast-load)
