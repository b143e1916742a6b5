# Volume tests: the phantom, the canonicalisation, and every loader (DICOM, NIfTI, NRRD). Synthetic
# files are written by the tests themselves; the real DICOM tests read tests/data (fetched by
# tests/support/fetch-test-data.sh) and skip with a message when it is missing.
slabcast_add_gtest(ChestPhantomTest SOURCES ChestPhantomTest.cpp LIBS slabcast::volume LABELS unit)

set(volume_test_libs slabcast::volume slabcast_gdcm slabcast_nifti slabcast_teem ZLIB::ZLIB)
find_package(ZLIB REQUIRED)
foreach(test OrientationTest PhantomSpecTest VolumeLoaderTest DicomSeriesLoaderTest DicomRealDataTest
             NiftiLoaderTest NrrdLoaderTest CrossFormatTest)
  slabcast_add_gtest(${test} SOURCES ${test}.cpp LIBS ${volume_test_libs} LABELS unit TIMEOUT 120)
endforeach()
