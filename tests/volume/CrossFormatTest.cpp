// One CT stored three ways, each in its own voxel order (DICOM axial series, NIfTI in RAS order,
// NRRD with permuted axes): all three load to the same canonical grid, voxel for voxel.
#include <string>

#include <gtest/gtest.h>

#include "TestDicomWriter.hpp"
#include "TestFileWriters.hpp"
#include "VolumeTestSupport.hpp"
#include "volume/VolumeLoader.hpp"

using namespace slabcast::volume;
using namespace slabcast::volume::test;

TEST(CrossFormat, DicomNiftiAndNrrdLoadToTheSameGrid) {
    TempDir dir;
    const Volume truth = makeTruth({7, 6, 5}, {0.7, 0.7, 2.5}, {-2.1, 1.75, -60.0});

    std::filesystem::create_directory(dir / "dicom");
    writeDicomSeries(dir / "dicom", layOut(truth, {}));  // LPS, the DICOM axial default
    FileLayout ras;
    ras.reversed = {true, true, false};  // i to the right, j anterior: NIfTI's RAS order
    writeNifti(dir / "ct.nii.gz", layOut(truth, ras));
    const FileLayout permuted{{2, 0, 1}, {false, true, false}};  // k fastest, then i, then j reversed
    writeNrrd(dir / "ct.nrrd", layOut(truth, permuted),
              {"left-posterior-superior", NrrdEncoding::Gzip, false, true});

    auto fromDicom = loadVolume(dir / "dicom");
    auto fromNifti = loadVolume(dir / "ct.nii.gz");
    auto fromNrrd = loadVolume(dir / "ct.nrrd");
    ASSERT_TRUE(fromDicom) << fromDicom.error().message;
    ASSERT_TRUE(fromNifti) << fromNifti.error().message;
    ASSERT_TRUE(fromNrrd) << fromNrrd.error().message;
    expectSameGrid(truth, **fromDicom);
    expectSameGrid(**fromDicom, **fromNifti);
    expectSameGrid(**fromDicom, **fromNrrd);
}
