# The soak: slabcast-load --soak against the real server (60 s; client/load/README.md has a
# 20-minute run). Label integration: it needs no GPU, only the loopback.
slabcast_add_gtest(SoakTest SOURCES SoakTest.cpp LIBS slabcast_test_net LABELS integration TIMEOUT 300)
add_dependencies(SoakTest slabcast-server slabcast-load)
# The soak's leak rule, on made-up RSS series (no server).
slabcast_add_gtest(SoakReportTest SOURCES SoakReportTest.cpp LIBS slabcast::load LABELS unit)
