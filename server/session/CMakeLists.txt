# slabcast_session: the volume catalogue and the store that loads it lazily, per-session stream
# settings, the render workers with their latest-wins session slots, and the server's metrics. No networking here (that is server/net).
add_library(slabcast_session STATIC
  Catalog.cpp
  ErrorCalibration.cpp
  QualityLadder.cpp
  StreamSettings.cpp
  ServerMetrics.cpp
  VolumeStore.cpp
  RenderService.cpp
  FaultInjection.cpp)
add_library(slabcast::session ALIAS slabcast_session)
slabcast_export_headers(slabcast_session session)
target_link_libraries(slabcast_session
  PUBLIC slabcast::proto slabcast::volume slabcast::render slabcast::payload Threads::Threads
  PRIVATE slabcast::quality
  PRIVATE slabcast_warnings)
