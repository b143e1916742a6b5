# client: the native viewer, the browser client and the load tester (later issues).
add_subdirectory(native)
add_subdirectory(load)
add_subdirectory(web)
