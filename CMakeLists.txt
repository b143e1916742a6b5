cmake_minimum_required(VERSION 3.25)
project(slabcast VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(SLABCAST_WERROR "Treat warnings as errors" OFF)
option(SLABCAST_BUILD_TESTS "Build the tests" ON)
# proto/ and client/ alone: how ctest ClientBuildsAlone (tests/client) shows that the clients need
# nothing from server/ or shaders/.
option(SLABCAST_CLIENT_ONLY "Build only proto/ and client/" OFF)

# Warnings live in one INTERFACE target that every slabcast target links privately.
add_library(slabcast_warnings INTERFACE)
target_compile_options(slabcast_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                                   $<$<BOOL:${SLABCAST_WERROR}>:-Werror>)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(EmbedFile)
include(ExportHeaders)
include(Sanitizers)
include(Fuzzing)

find_package(PkgConfig REQUIRED)
find_package(glm CONFIG QUIET)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(Threads REQUIRED)
# Debian 12's OpenImageIO CMake config points at /usr/include/opencv4 and PyImath files that are not
# installed; its pkg-config file is clean, so every target uses this one: slabcast::oiio.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET GLOBAL OpenImageIO)
add_library(slabcast::oiio ALIAS PkgConfig::OIIO)

add_subdirectory(proto)
if(NOT SLABCAST_CLIENT_ONLY)
  add_subdirectory(shaders)
  add_subdirectory(server)
endif()
add_subdirectory(client)

if(SLABCAST_BUILD_TESTS AND NOT SLABCAST_CLIENT_ONLY)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SLABCAST_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
