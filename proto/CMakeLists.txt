# proto: what every side agrees on. The view schema (messages.json), its codec, the projection
# geometry and Result<T>. Pure C++ with GLM and nlohmann-json only.
slabcast_embed_files(slabcast_proto_embedded slabcast::proto::embedded messages.json)

add_library(slabcast_proto STATIC
  src/Result.cpp
  src/ViewCodec.cpp
  src/Geometry.cpp
  src/ProtocolDefinition.cpp
  src/FrameHeader.cpp
  src/MessageCodec.cpp
  src/ServerMessageSchema.cpp
  src/SettingsSchema.cpp)
add_library(slabcast::proto ALIAS slabcast_proto)
# The metric table (proto/metrics.json) as slabcast/proto/MetricNames.hpp.
include(MetricNames)
slabcast_metric_names(${CMAKE_CURRENT_BINARY_DIR}/generated/include/slabcast/proto/MetricNames.hpp)
target_include_directories(slabcast_proto PUBLIC include ${CMAKE_CURRENT_BINARY_DIR}/generated/include)
target_link_libraries(slabcast_proto
  PUBLIC nlohmann_json::nlohmann_json $<TARGET_NAME_IF_EXISTS:glm::glm>
  PRIVATE slabcast_proto_embedded slabcast_warnings)
target_compile_definitions(slabcast_proto PUBLIC GLM_FORCE_CXX17)
add_subdirectory(payload)
