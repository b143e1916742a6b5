# slabcast_volume: the canonical volume grid, its loaders (DICOM, NIfTI, NRRD) and the built-in phantom.
add_library(slabcast_volume STATIC
  ChestPhantom.cpp
  VolumeLoader.cpp)
add_library(slabcast::volume ALIAS slabcast_volume)
target_include_directories(slabcast_volume PUBLIC ${CMAKE_SOURCE_DIR}/server)
target_link_libraries(slabcast_volume PUBLIC slabcast::proto PRIVATE slabcast_warnings)
