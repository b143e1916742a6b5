# Volume tests: the phantom, the canonicalisation, and every loader (DICOM, NIfTI, NRRD). Synthetic
# files are written by the tests themselves; the real DICOM tests read tests/data (fetched by
# tests/support/fetch-test-data.sh) and skip with a message when it is missing.
slabcast_add_gtest(ChestPhantomTest SOURCES ChestPhantomTest.cpp LIBS slabcast::volume LABELS unit)

set(volume_test_libs slabcast::volume slabcast::volume_dicom slabcast_gdcm slabcast_nifti slabcast_teem ZLIB::ZLIB)
find_package(ZLIB REQUIRED)
foreach(test OrientationTest PhantomSpecTest VolumeLoaderTest DicomSeriesLoaderTest DicomRealDataTest
             NiftiLoaderTest NrrdLoaderTest CrossFormatTest DicomReaderProcessTest)
  slabcast_add_gtest(${test} SOURCES ${test}.cpp LIBS ${volume_test_libs} LABELS unit TIMEOUT 120)
endforeach()
target_compile_definitions(DicomReaderProcessTest PRIVATE SLABCAST_VOLUME_TEST_FILES="${CMAKE_CURRENT_SOURCE_DIR}/data")
# 1,600 header corruptions, each through a fresh slabcast-dicom-reader (about 60 ms each on a busy
# 2-core machine: GDCM's start-up).
set_tests_properties(DicomReaderProcessTest PROPERTIES TIMEOUT 600)
