// NIfTI-1 round trips: every voxel order, sform and qform, .nii and .nii.gz, scaling.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "TestFileWriters.hpp"
#include "VolumeTestSupport.hpp"
#include "volume/VolumeLoader.hpp"

using namespace slabcast::volume;
using namespace slabcast::volume::test;
using slabcast::proto::ErrorCode;

TEST(NiftiLoader, EveryVoxelOrderWithSformComesBack) {
    TempDir dir;
    const Volume truth = voxelOrderTruth();
    int n = 0;
    for (const FileLayout& layout : allLayouts()) {
        const std::string path = dir / ("v" + std::to_string(n++) + ".nii");
        writeNifti(path, layOut(truth, layout));
        expectLoadsAs(truth, path);
    }
}

TEST(NiftiLoader, QformInGzipComesBack) {
    TempDir dir;
    const Volume truth = makeTruth({6, 5, 4}, {0.8, 0.8, 1.5}, {100.0, -50.0, 12.0});
    FileLayout ras;  // the usual NIfTI order: i to the right, j anterior
    ras.reversed = {true, true, false};
    for (const FileLayout& layout : {ras, FileLayout{{2, 0, 1}, {false, true, true}}}) {
        const std::string path = dir / "q.nii.gz";
        writeNifti(path, layOut(truth, layout), {NiftiTransform::Qform, DT_INT16});
        ASSERT_TRUE(std::filesystem::exists(path));
        auto v = loadVolume(path);
        ASSERT_TRUE(v) << v.error().message;
        expectSameGrid(truth, **v, 1e-3);  // the quaternion is stored in float
    }
}

TEST(NiftiLoader, AppliesSclSlopeAndInter) {
    TempDir dir;
    const Volume truth = makeTruth();
    writeNifti(dir / "u.nii", layOut(truth, {}), {NiftiTransform::Sform, DT_UINT16});
    expectLoadsAs(truth, dir / "u.nii");
}

TEST(NiftiLoader, NoTransformUsesPixdimWithAWarning) {
    TempDir dir;
    const Volume truth = makeTruth();
    writeNifti(dir / "p.nii", layOut(truth, {}), {NiftiTransform::None, DT_INT16});
    const auto v = loadWithOneWarning(dir / "p.nii", "neither sform nor qform");
    ASSERT_TRUE(v);
    EXPECT_EQ(v->dims, truth.dims);
    EXPECT_NEAR(v->spacingMm.z, truth.spacingMm.z, 1e-6);
}

TEST(NiftiLoader, TruncatedFileIsAnError) {
    TempDir dir;
    for (const std::string name : {"t.nii", "t.nii.gz"}) {
        writeNifti(dir / name, layOut(makeTruth({20, 20, 20}), {}));
        std::filesystem::resize_file(dir / name, std::filesystem::file_size(dir / name) - 30);
        SCOPED_TRACE(name);
        expectLoadError(dir / name, ErrorCode::CorruptData, {dir / name});
    }
}

TEST(NiftiLoader, ObliqueAffineIsRefusedNamingFileAndAngle) {
    TempDir dir;
    FileGrid g = layOut(makeTruth(), {});
    const double r = 8.0 * M_PI / 180.0;
    g.stepLpsMm[1] = glm::dvec3(0, std::cos(r), std::sin(r)) * 0.9;
    g.stepLpsMm[2] = glm::dvec3(0, -std::sin(r), std::cos(r)) * 2.5;
    writeNifti(dir / "tilted.nii", g);
    expectLoadError(dir / "tilted.nii", ErrorCode::Unsupported, {"tilted.nii: oblique", "8.0 deg"});
}

TEST(NiftiLoader, FourDimensionalFileGivesItsFirstVolumeWithAWarning) {
    TempDir dir;
    const Volume truth = makeTruth();
    const FileGrid g = layOut(truth, {});
    const int dims[8] = {4, g.dims.x, g.dims.y, g.dims.z, 2, 1, 1, 1};
    nifti_image* nim = nifti_make_new_nim(dims, DT_INT16, 1);
    auto* d = static_cast<int16_t*>(nim->data);
    for (std::size_t n = 0; n < g.hu.size(); ++n) {
        d[n] = g.hu[n];
        d[n + g.hu.size()] = 5;  // the second volume
    }
    nim->pixdim[1] = nim->dx = static_cast<float>(truth.spacingMm.x);
    nim->pixdim[2] = nim->dy = static_cast<float>(truth.spacingMm.y);
    nim->pixdim[3] = nim->dz = static_cast<float>(truth.spacingMm.z);
    nim->sform_code = NIFTI_XFORM_SCANNER_ANAT;  // LPS axes: x and y negated in NIfTI's RAS
    nim->sto_xyz = mat44{};
    nim->sto_xyz.m[0][0] = -nim->dx;
    nim->sto_xyz.m[1][1] = -nim->dy;
    nim->sto_xyz.m[2][2] = nim->dz;
    nim->sto_xyz.m[3][3] = 1.0f;
    nim->nifti_type = NIFTI_FTYPE_NIFTI1_1;
    ASSERT_EQ(nifti_set_filenames(nim, (dir / "four.nii").c_str(), 0, 1), 0);
    nifti_image_write(nim);
    nifti_image_free(nim);
    std::vector<std::string> warnings;
    LoadOptions o = warningsInto(warnings);
    auto v = loadVolume(dir / "four.nii", o);
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ((*v)->hu, truth.hu);
    EXPECT_TRUE(std::any_of(warnings.begin(), warnings.end(), [](const std::string& w) {
        return w.find("first volume") != std::string::npos;
    }));
}
