# client: the connection library the clients share, the native viewer, the browser client and the
# load tester.
add_subdirectory(connection)
add_subdirectory(native)
add_subdirectory(load)
add_subdirectory(web)
