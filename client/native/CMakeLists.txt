# slabcast-view: the native stereo viewer (its websocket through slabcast::connection; GLFW + OpenGL
# window when GLFW is found, else --snapshot only). A library plus a thin main, so tests link the library.
pkg_check_modules(GLFW QUIET IMPORTED_TARGET glfw3)
find_package(CLI11 CONFIG QUIET)

add_library(slabcast_viewer STATIC
  ConnectionMessages.cpp
  InteractionController.cpp
  KeyHelp.cpp
  LinkReadout.cpp
  SnapshotRunner.cpp
  StereoMode.cpp
  StreamClient.cpp
  ViewerCommand.cpp
  ViewerSession.cpp)
add_library(slabcast::viewer ALIAS slabcast_viewer)
# The interaction constants shared with the browser client, generated from proto/interaction.json.
include(InteractionConstants)
slabcast_interaction_constants(CXX ${CMAKE_CURRENT_BINARY_DIR}/generated/InteractionConstants.hpp)
target_include_directories(slabcast_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(slabcast_viewer
  PUBLIC slabcast::proto slabcast::payload slabcast::connection nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE slabcast::oiio $<TARGET_NAME_IF_EXISTS:CLI11::CLI11> slabcast_warnings)

if(GLFW_FOUND)
  slabcast_embed_files(slabcast_viewer_shaders slabcast::viewer::shaders
    shaders/present_fullscreen.vert shaders/present_stereo.frag shaders/present_text.vert shaders/present_text.frag)
  target_sources(slabcast_viewer PRIVATE
    GlApi.cpp
    GlProgramBuilder.cpp
    OverlayText.cpp
    StereoPresenter.cpp
    ViewerWindow.cpp)
  # GL functions come through glfwGetProcAddress (GlApi), so nothing links libGL; GLFW loads it.
  target_link_libraries(slabcast_viewer PRIVATE PkgConfig::GLFW slabcast_viewer_shaders)
  target_compile_definitions(slabcast_viewer PUBLIC SLABCAST_VIEWER_HAS_WINDOW=1)
else()
  message(STATUS "slabcast-view: GLFW (libglfw3-dev) not found: building --snapshot only")
  target_sources(slabcast_viewer PRIVATE NoWindow.cpp)
endif()

add_executable(slabcast-view main.cpp)
target_link_libraries(slabcast-view PRIVATE slabcast::viewer slabcast_warnings)
