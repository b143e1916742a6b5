# The clients' own tests: the check that they build without server/.

# slabcast-view and slabcast-load built in a tree of proto/ and client/ only (client-builds-alone.sh),
# with this build's compiler launcher (ccache, where set), so a repeat costs little.
add_test(NAME ClientBuildsAlone
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/client-builds-alone.sh ${CMAKE_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/client-alone "${CMAKE_CXX_COMPILER_LAUNCHER}")
set_tests_properties(ClientBuildsAlone PROPERTIES LABELS unit TIMEOUT 600)
