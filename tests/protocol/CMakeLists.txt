# What proto/ holds: the view codec and the projection geometry; protocol conformance (the vectors in
# proto/vectors through the C++ codec and, with node, the JavaScript one); the payload library's pair
# encodings' round trips and its image file writer.
slabcast_add_gtest(ViewCodecTest SOURCES ViewCodecTest.cpp LIBS slabcast::proto nlohmann_json::nlohmann_json LABELS unit protocol)
slabcast_add_gtest(GeometryTest SOURCES GeometryTest.cpp LIBS slabcast::proto LABELS unit)
slabcast_add_gtest(ProtocolVectorsTest SOURCES ProtocolVectorsTest.cpp LIBS slabcast::proto nlohmann_json::nlohmann_json
  LABELS unit protocol TIMEOUT 60)
target_compile_definitions(ProtocolVectorsTest PRIVATE SLABCAST_VECTORS_DIR="${CMAKE_SOURCE_DIR}/proto/vectors")

slabcast_add_gtest(ImageCodecTest SOURCES ImageCodecTest.cpp LIBS slabcast::payload LABELS unit protocol TIMEOUT 60)
slabcast_add_gtest(JpegLsCodecTest SOURCES JpegLsCodecTest.cpp LIBS slabcast::payload LABELS unit protocol TIMEOUT 60)
slabcast_add_gtest(VideoCodecTest SOURCES VideoCodecTest.cpp LIBS slabcast::payload slabcast::payload_vp9 LABELS unit protocol TIMEOUT 60)
slabcast_add_gtest(ImageFileWriterTest SOURCES ImageFileWriterTest.cpp LIBS slabcast::payload LABELS unit TIMEOUT 60)

find_program(SLABCAST_NODE node)
if(SLABCAST_NODE)
  add_test(NAME ProtocolVectorsJs COMMAND ${SLABCAST_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/vectors.test.mjs)
  set_tests_properties(ProtocolVectorsJs PROPERTIES LABELS "unit;protocol;static" TIMEOUT 60)
  # The browser's interaction constants are the JSON's (the native side: tests/client/InteractionConstantsTest).
  add_test(NAME InteractionConstantsJs COMMAND ${SLABCAST_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/interaction-constants.mjs
    ${SLABCAST_WEB_ROOT} ${CMAKE_SOURCE_DIR}/proto/interaction.json)
  set_tests_properties(InteractionConstantsJs PROPERTIES LABELS "unit;protocol;static" TIMEOUT 60)
else()
  message(STATUS "node not found: the JavaScript protocol vectors will not run")
endif()
