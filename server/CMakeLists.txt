# server: volumes, renderers, the render CLI and (later) the streaming server. Each folder is a
# library; the executables are thin mains over them so tests link the libraries.
add_subdirectory(volume)
add_subdirectory(render)
add_subdirectory(app-render)
add_subdirectory(access)
add_subdirectory(session)
add_subdirectory(net)
add_subdirectory(app-server)
add_subdirectory(app-bench)
