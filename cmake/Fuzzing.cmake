# SLABCAST_FUZZ=ON: builds the libFuzzer targets in tests/fuzz with clang-14. Every library they link
# is compiled with coverage and sanitizers (-fsanitize=fuzzer-no-link,address,undefined); the targets
# link libFuzzer's main. Use its own build folder:
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -DSLABCAST_FUZZ=ON -DSLABCAST_BUILD_TESTS=OFF
#   cmake --build build-fuzz --target slabcast_fuzzers
# tests/ci/fuzz.sh does this and runs each target.
option(SLABCAST_FUZZ "Build the libFuzzer targets (clang only)" OFF)

if(SLABCAST_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SLABCAST_FUZZ needs clang (CC=clang-14 CXX=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(SLABCAST_SANITIZE)
    message(FATAL_ERROR "SLABCAST_FUZZ brings its own sanitizers; leave SLABCAST_SANITIZE empty")
  endif()
  set(flags -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_compile_options(${flags})
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(SLABCAST_SANITIZED=1 SLABCAST_FUZZING=1)
endif()
