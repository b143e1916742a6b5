# RenderService and its volume residency on fake renderers (FakeRendering.hpp): no GPU, no network.
slabcast_add_gtest(RenderServiceTest SOURCES RenderServiceTest.cpp
  LIBS slabcast::session LABELS unit TIMEOUT 120)
target_include_directories(RenderServiceTest PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
slabcast_add_gtest(VolumeResidencyTest SOURCES VolumeResidencyTest.cpp
  LIBS slabcast::session LABELS unit TIMEOUT 120)
target_include_directories(VolumeResidencyTest PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
slabcast_add_gtest(QualityLadderTest SOURCES QualityLadderTest.cpp LIBS slabcast::session LABELS unit)
slabcast_add_gtest(ErrorCalibrationTest SOURCES ErrorCalibrationTest.cpp LIBS slabcast::session LABELS unit)
slabcast_add_gtest(FaultInjectionTest SOURCES FaultInjectionTest.cpp LIBS slabcast::session LABELS unit TIMEOUT 60)
# SessionProtocol without a socket (no libwebsockets, no render service): admission, dispatch, the
# rate limit, hello and stats.
slabcast_add_gtest(SessionProtocolTest SOURCES SessionProtocolTest.cpp
  LIBS slabcast::net_protocol LABELS unit TIMEOUT 60)
