# SLABCAST_SANITIZE: build everything (libraries, executables, tests) under sanitizers.
#   -DSLABCAST_SANITIZE=address,undefined   AddressSanitizer + UndefinedBehaviorSanitizer
#   -DSLABCAST_SANITIZE=thread              ThreadSanitizer
# One sanitizer set per build folder (tests/ci/sanitizers.sh uses build-asan/ and build-tsan/). UBSan
# findings stop the program (-fno-sanitize-recover), so ctest sees them as failures. Runtime options
# and the suppressions for library code (tests/ci/*.supp, each with its reason) are set by the CI
# script through ASAN_OPTIONS / UBSAN_OPTIONS / TSAN_OPTIONS.
set(SLABCAST_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined or thread (empty: none)")
# Tests run several times slower under a sanitizer (StreamServerTest under TSan on the loaded 2-core
# machine: 10 to 50 s a case against 1 to 5), so their timeouts (slabcast_add_gtest) are multiplied.
set(SLABCAST_SANITIZE_TIMEOUT_FACTOR 1)

if(SLABCAST_SANITIZE)
  if(NOT SLABCAST_SANITIZE MATCHES "^(address,undefined|undefined,address|address|undefined|thread)$")
    message(FATAL_ERROR "SLABCAST_SANITIZE=${SLABCAST_SANITIZE}: expected address,undefined or thread")
  endif()
  set(flags -fsanitize=${SLABCAST_SANITIZE} -fno-omit-frame-pointer)
  if(SLABCAST_SANITIZE MATCHES "undefined")
    list(APPEND flags -fno-sanitize-recover=undefined)
  endif()
  add_compile_options(${flags})
  add_link_options(${flags})
  # The sanitizers make GCC's flow analysis noisier (-Wmaybe-uninitialized false alarms inside
  # instrumented inlined code); those are not findings, and the plain build keeps the warning.
  add_compile_options(-Wno-maybe-uninitialized)
  add_compile_definitions(SLABCAST_SANITIZED=1)
  set(SLABCAST_SANITIZE_TIMEOUT_FACTOR 4)
  message(STATUS "slabcast: sanitizers ${SLABCAST_SANITIZE}")
endif()
