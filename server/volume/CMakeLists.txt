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

# GDCM lives in slabcast_volume_dicom, which only the DICOM child process (slabcast-dicom-reader) and
# the tests and fuzz targets that exercise it in-process link: Debian builds GDCM with assertions on,
# so a corrupt file may abort whoever reads it (DicomReaderProcess.hpp). The canonical grid and the
# reply codec live there too because the child needs them.
add_library(slabcast_volume_dicom STATIC
  DicomFileCheck.cpp
  DicomReaderWire.cpp
  DicomSeriesLoader.cpp
  DicomSlice.cpp
  Orientation.cpp)
add_library(slabcast::volume_dicom ALIAS slabcast_volume_dicom)
# The headers only this folder's sources include (the DICOM reading behind the child process, the
# phantom's parts, the HU clamp).
set(volume_private_headers DicomSeriesLoader.hpp DicomSlice.hpp HuClamp.hpp PhantomRandom.hpp)
slabcast_export_headers(slabcast_volume_dicom volume PRIVATE ${volume_private_headers})
target_link_libraries(slabcast_volume_dicom PUBLIC slabcast::proto
                                            PRIVATE slabcast_gdcm ZLIB::ZLIB slabcast_warnings)

add_executable(slabcast-dicom-reader dicom_reader_main.cpp)
target_link_libraries(slabcast-dicom-reader PRIVATE slabcast::volume_dicom slabcast_warnings)
target_include_directories(slabcast-dicom-reader PRIVATE ${CMAKE_BINARY_DIR}/private-headers/volume)

add_library(slabcast_volume STATIC
  ChestPhantom.cpp
  DicomReaderProcess.cpp
  NiftiLoader.cpp
  NrrdLoader.cpp
  PhantomAnatomy.cpp
  PhantomSpec.cpp
  VolumeLoader.cpp)
add_library(slabcast::volume ALIAS slabcast_volume)
slabcast_export_headers(slabcast_volume volume PRIVATE ${volume_private_headers})
target_link_libraries(slabcast_volume PUBLIC slabcast::proto slabcast::volume_dicom
                                      PRIVATE slabcast_nifti slabcast_teem ZLIB::ZLIB slabcast_warnings)
# Whatever loads volumes needs the reader built; the build tree's copy is the last place it is
# looked for (next to the running executable comes first), so tests find it wherever they run.
add_dependencies(slabcast_volume slabcast-dicom-reader)
set_source_files_properties(DicomReaderProcess.cpp PROPERTIES COMPILE_DEFINITIONS
                            SLABCAST_DICOM_READER_BUILD_PATH="$<TARGET_FILE:slabcast-dicom-reader>")
