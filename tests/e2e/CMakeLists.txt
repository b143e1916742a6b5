# End-to-end tests of the clients against a real slabcast-server on 127.0.0.1: slabcast-view's
# snapshot mode against slabcast-render, its window under Xvfb and the browser client in Chromium.
# Label e2e; the viewer's unit tests are in tests/client.

# The server launcher is the integration tests' (tests/support: ServerProcess).
if(TARGET slabcast_test_net)
  slabcast_add_gtest(ViewerSnapshotTest SOURCES ViewerSnapshotTest.cpp
    LIBS slabcast_test_net slabcast::payload LABELS e2e TIMEOUT 180)
  target_compile_definitions(ViewerSnapshotTest PRIVATE
    SLABCAST_VIEW_PATH="$<TARGET_FILE:slabcast-view>" SLABCAST_RENDER_PATH="$<TARGET_FILE:slabcast-render>")
  add_dependencies(ViewerSnapshotTest slabcast-view slabcast-render slabcast-server)
endif()

# The browser client in Debian's Chromium through playwright-core (npm ci here installs it). The
# script exits 77 (skipped) when Chromium or node_modules is missing.
find_program(SLABCAST_NODE node)
if(SLABCAST_NODE)
  add_test(NAME BrowserClientTest
    COMMAND ${SLABCAST_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/BrowserClientTest.mjs $<TARGET_FILE:slabcast-server>
            ${SLABCAST_WEB_ROOT}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(BrowserClientTest PROPERTIES LABELS e2e TIMEOUT 150 SKIP_RETURN_CODE 77)
else()
  message(STATUS "node not found: BrowserClientTest is not registered")
endif()

# slabcast-view's window under Xvfb, driven by xdotool (exits 77 when either is missing). Only when the
# viewer was built with its window (GLFW found).
get_target_property(viewer_defs slabcast_viewer INTERFACE_COMPILE_DEFINITIONS)
if(SLABCAST_NODE AND "SLABCAST_VIEWER_HAS_WINDOW=1" IN_LIST viewer_defs)
  add_test(NAME ViewerWindowTest
    COMMAND ${SLABCAST_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/ViewerWindowTest.mjs $<TARGET_FILE:slabcast-view>
            $<TARGET_FILE:slabcast-server>
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(ViewerWindowTest PROPERTIES LABELS e2e TIMEOUT 150 SKIP_RETURN_CODE 77)
endif()
