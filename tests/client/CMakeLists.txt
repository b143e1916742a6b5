# The clients' own tests: their unit tests, and the check that they build without server/.

slabcast_add_gtest(ViewerSessionTest SOURCES ViewerSessionTest.cpp LIBS slabcast::viewer slabcast::payload LABELS unit TIMEOUT 60)
slabcast_add_gtest(InteractionControllerTest SOURCES InteractionControllerTest.cpp LIBS slabcast::viewer
  LABELS unit TIMEOUT 60)
slabcast_add_gtest(KeyHelpTest SOURCES KeyHelpTest.cpp LIBS slabcast::viewer LABELS unit TIMEOUT 60)
slabcast_add_gtest(InteractionConstantsTest SOURCES InteractionConstantsTest.cpp LIBS slabcast::viewer
  LABELS unit TIMEOUT 60)
target_compile_definitions(InteractionConstantsTest PRIVATE
  SLABCAST_INTERACTION_JSON="${CMAKE_SOURCE_DIR}/proto/interaction.json")

# slabcast-load's reading of /metrics, and the soak's leak rule on made-up RSS series (no server).
slabcast_add_gtest(PrometheusTextTest SOURCES PrometheusTextTest.cpp LIBS slabcast::load LABELS unit)
slabcast_add_gtest(SoakReportTest SOURCES SoakReportTest.cpp LIBS slabcast::load LABELS unit)
# slabcast-load's report: bytes a pair and the link's share used, on made-up results.
slabcast_add_gtest(LoadReportTest SOURCES LoadReportTest.cpp LIBS slabcast::load LABELS unit)

# slabcast-view and slabcast-load built in a tree of proto/ and client/ only (client-builds-alone.sh),
# with this build's compiler launcher (ccache, where set), so a repeat costs little.
add_test(NAME ClientBuildsAlone
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/client-builds-alone.sh ${CMAKE_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/client-alone "${CMAKE_CXX_COMPILER_LAUNCHER}")
set_tests_properties(ClientBuildsAlone PROPERTIES LABELS "unit;static" TIMEOUT 600)
