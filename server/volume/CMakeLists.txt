# slabcast_volume: the canonical volume grid, its loaders (DICOM, NIfTI, NRRD) and the built-in phantom.

# Debian 12's CMake package configs for all three libraries are broken: GDCMTargets.cmake fails unless
# the gdcm command-line tools are installed, NIFTITargets.cmake points at /usr/lib instead of the
# multiarch folder, and TeemConfig.cmake at the package's build tree. So the headers and libraries
# are found directly and wrapped in imported targets here.
function(slabcast_import_library target header)
  cmake_parse_arguments(L "" "" "LIBS;PATH_SUFFIXES" ${ARGN})
  find_path(${target}_INCLUDE_DIR ${header} PATH_SUFFIXES ${L_PATH_SUFFIXES} REQUIRED)
  add_library(${target} INTERFACE IMPORTED GLOBAL)
  set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${${target}_INCLUDE_DIR}")
  foreach(lib IN LISTS L_LIBS)
    find_library(${target}_${lib}_LIBRARY NAMES ${lib} PATHS /usr/lib/Teem-1.12.0 REQUIRED)
    target_link_libraries(${target} INTERFACE "${${target}_${lib}_LIBRARY}")
  endforeach()
endfunction()

find_package(ZLIB REQUIRED)
if(NOT TARGET slabcast_gdcm)
  slabcast_import_library(slabcast_gdcm gdcmReader.h PATH_SUFFIXES gdcm-3.0
                          LIBS gdcmMSFF gdcmDSED gdcmIOD gdcmDICT gdcmCommon)
  slabcast_import_library(slabcast_nifti nifti1_io.h PATH_SUFFIXES nifti LIBS niftiio znz)
  slabcast_import_library(slabcast_teem teem/nrrd.h LIBS teem)
endif()

add_library(slabcast_volume STATIC
  ChestPhantom.cpp
  DicomFileCheck.cpp
  DicomSeriesLoader.cpp
  DicomSlice.cpp
  NiftiLoader.cpp
  NrrdLoader.cpp
  Orientation.cpp
  PhantomAnatomy.cpp
  PhantomSpec.cpp
  VolumeLoader.cpp)
add_library(slabcast::volume ALIAS slabcast_volume)
target_include_directories(slabcast_volume PUBLIC ${CMAKE_SOURCE_DIR}/server)
target_link_libraries(slabcast_volume PUBLIC slabcast::proto
                                      PRIVATE slabcast_gdcm slabcast_nifti slabcast_teem ZLIB::ZLIB slabcast_warnings)
