# A session's stream settings and how a settings message changes them: proto only, so their own
# library, which the client-message fuzz target links without the render stack behind the session.
add_library(slabcast_stream_settings STATIC StreamSettings.cpp)
add_library(slabcast::stream_settings ALIAS slabcast_stream_settings)
slabcast_export_headers(slabcast_stream_settings session)
target_link_libraries(slabcast_stream_settings PUBLIC slabcast::proto PRIVATE slabcast_warnings)

# slabcast_session: the volume catalogue and the store that loads it lazily, per-session stream
# settings, the render workers with their latest-wins session slots, and the server's metrics. No networking here
# (that is server/net). The render service's rooms: README.md.
add_library(slabcast_session STATIC
  Catalog.cpp
  ErrorCalibration.cpp
  LinkFit.cpp
  QualityLadder.cpp
  ServerMetrics.cpp
  VolumeStore.cpp
  EncodedPairCache.cpp
  WorkerPlacement.cpp
  VolumeCalibrations.cpp
  IdleCalibrator.cpp
  SessionSlots.cpp
  RenderWorker.cpp
  RenderService.cpp
  FaultInjection.cpp
  SessionVideo.cpp)
add_library(slabcast::session ALIAS slabcast_session)
slabcast_export_headers(slabcast_session session)
find_package(OpenSSL REQUIRED)  # Catalog's opaque ids (SHA-256)
target_link_libraries(slabcast_session
  PUBLIC slabcast::stream_settings slabcast::proto slabcast::volume slabcast::render slabcast::payload Threads::Threads
  PRIVATE slabcast::quality OpenSSL::Crypto
  PRIVATE slabcast_warnings)
