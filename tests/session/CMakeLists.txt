# RenderService and its volume residency on fake renderers (FakeRendering.hpp): no GPU, no network.
slabcast_add_gtest(RenderServiceTest SOURCES RenderServiceTest.cpp
  LIBS slabcast::session LABELS unit TIMEOUT 120)
target_include_directories(RenderServiceTest PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
slabcast_add_gtest(VolumeResidencyTest SOURCES VolumeResidencyTest.cpp
  LIBS slabcast::session LABELS unit TIMEOUT 120)
target_include_directories(VolumeResidencyTest PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The render service's rooms, each on its own (server/session/README.md).
slabcast_add_gtest(EncodedPairCacheTest SOURCES EncodedPairCacheTest.cpp LIBS slabcast::session LABELS unit TIMEOUT 60)
slabcast_add_gtest(WorkerPlacementTest SOURCES WorkerPlacementTest.cpp LIBS slabcast::session LABELS unit TIMEOUT 60)
slabcast_add_gtest(SessionSlotsTest SOURCES SessionSlotsTest.cpp LIBS slabcast::session LABELS unit TIMEOUT 60)
slabcast_add_gtest(SessionVideoTest SOURCES SessionVideoTest.cpp LIBS slabcast::session slabcast::payload LABELS unit TIMEOUT 60)
slabcast_add_gtest(VolumeCalibrationsTest SOURCES VolumeCalibrationsTest.cpp LIBS slabcast::session LABELS unit TIMEOUT 60)
slabcast_add_gtest(IdleCalibratorTest SOURCES IdleCalibratorTest.cpp LIBS slabcast::session LABELS unit TIMEOUT 60)
target_include_directories(IdleCalibratorTest PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
slabcast_add_gtest(RenderWorkerTest SOURCES RenderWorkerTest.cpp LIBS slabcast::session LABELS unit TIMEOUT 120)
target_include_directories(RenderWorkerTest PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
slabcast_add_gtest(QualityLadderTest SOURCES QualityLadderTest.cpp LIBS slabcast::session LABELS unit)
slabcast_add_gtest(LinkFitTest SOURCES LinkFitTest.cpp LIBS slabcast::session LABELS unit TIMEOUT 60)
slabcast_add_gtest(ErrorCalibrationTest SOURCES ErrorCalibrationTest.cpp LIBS slabcast::session LABELS unit)
slabcast_add_gtest(FaultInjectionTest SOURCES FaultInjectionTest.cpp LIBS slabcast::session LABELS unit TIMEOUT 60)
slabcast_add_gtest(CatalogTest SOURCES CatalogTest.cpp LIBS slabcast::session LABELS unit TIMEOUT 60)
slabcast_add_gtest(StreamSettingsTest SOURCES StreamSettingsTest.cpp LIBS slabcast::stream_settings LABELS unit TIMEOUT 60)
# SessionProtocol without a socket (no libwebsockets, no render service): admission, dispatch, the
# rate limit, hello and stats.
slabcast_add_gtest(SessionProtocolTest SOURCES SessionProtocolTest.cpp
  LIBS slabcast::net_protocol LABELS unit TIMEOUT 60)
# The link estimate and the write gate of congestion control, from synthetic socket samples.
slabcast_add_gtest(LinkEstimatorTest SOURCES LinkEstimatorTest.cpp
  LIBS slabcast::net_protocol LABELS unit TIMEOUT 60)
# Named tokens, /metrics' bearer check and the audit lines of the protocol, without a socket.
slabcast_add_gtest(AccessProtocolTest SOURCES AccessProtocolTest.cpp
  LIBS slabcast::net_protocol LABELS unit TIMEOUT 60)
