# client: the native viewer, the browser client and the load tester (later issues).
add_subdirectory(load)
