// NRRD round trips: every voxel order, LPS / RAS / LAS spaces, raw and gzip, detached .nhdr.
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

TEST(NrrdLoader, EveryVoxelOrderInEverySpaceComesBack) {
    TempDir dir;
    const Volume truth = voxelOrderTruth();
    int n = 0;
    for (const char* space :
         {"left-posterior-superior", "right-anterior-superior", "left-anterior-superior"}) {
        for (const FileLayout& layout : allLayouts()) {
            const std::string path = dir / ("v" + std::to_string(n++) + ".nrrd");
            NrrdSpec spec;
            spec.space = space;
            writeNrrd(path, layOut(truth, layout), spec);
            SCOPED_TRACE(space);
            expectLoadsAs(truth, path);
        }
    }
}

TEST(NrrdLoader, GzipAndDetachedHeaders) {
    TempDir dir;
    const Volume truth = makeTruth({6, 5, 4}, {0.8, 0.8, 1.5}, {100.0, -50.0, 12.0});
    const FileLayout layout{{1, 2, 0}, {true, false, true}};
    const struct {
        const char* name;
        NrrdEncoding encoding;
        bool detached;
    } cases[] = {{"g.nrrd", NrrdEncoding::Gzip, false},
                 {"r.nhdr", NrrdEncoding::Raw, true},
                 {"gz.nhdr", NrrdEncoding::Gzip, true}};
    for (const auto& c : cases) {
        NrrdSpec spec;
        spec.encoding = c.encoding;
        spec.detached = c.detached;
        spec.space = "right-anterior-superior";
        writeNrrd(dir / c.name, layOut(truth, layout), spec);
        SCOPED_TRACE(c.name);
        expectLoadsAs(truth, dir / c.name);
    }
}

TEST(NrrdLoader, NoSpaceUsesSpacingsWithAWarning) {
    TempDir dir;
    const Volume truth = makeTruth();
    NrrdSpec spec;
    spec.withSpace = false;
    writeNrrd(dir / "s.nrrd", layOut(truth, {}), spec);
    const auto v = loadWithOneWarning(dir / "s.nrrd", "no space");
    ASSERT_TRUE(v);
    EXPECT_EQ(v->hu, truth.hu);
    EXPECT_NEAR(v->spacingMm.y, truth.spacingMm.y, 1e-9);
}

TEST(NrrdLoader, MissingDetachedDataIsAnErrorNamingTheHeader) {
    TempDir dir;
    NrrdSpec spec;
    spec.detached = true;
    writeNrrd(dir / "d.nhdr", layOut(makeTruth(), {}), spec);
    std::filesystem::remove(dir / "d.raw");
    expectLoadError(dir / "d.nhdr", ErrorCode::CorruptData, {"d.nhdr"});
}

TEST(NrrdLoader, ObliqueSpaceDirectionsAreRefused) {
    TempDir dir;
    FileGrid g = layOut(makeTruth(), {});
    g.stepLpsMm[0] = glm::dvec3(0.7 * std::cos(0.2), 0.7 * std::sin(0.2), 0);  // 11.5 deg
    writeNrrd(dir / "o.nrrd", g);
    expectLoadError(dir / "o.nrrd", ErrorCode::Unsupported, {"11.5 deg"});
}

TEST(NrrdLoader, TwoDimensionalImageIsOneSlice) {
    TempDir dir;
    {
        std::ofstream h(dir / "slice.nrrd", std::ios::binary);
        h << "NRRD0004\ntype: short\ndimension: 2\nsizes: 3 2\nspace: left-posterior-superior\n"
             "space directions: (-0.5,0,0) (0,0.5,0)\nspace origin: (10,20,30)\nendian: little\nencoding: "
             "raw\n\n";
        const int16_t values[6] = {1, 2, 3, 4, 5, 6};
        h.write(reinterpret_cast<const char*>(values), sizeof values);
    }
    auto v = loadVolume(dir / "slice.nrrd");
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ((*v)->dims, glm::ivec3(3, 2, 1));
    EXPECT_EQ((*v)->hu, (std::vector<int16_t>{3, 2, 1, 6, 5, 4}));  // i ran to the right: flipped
    EXPECT_NEAR((*v)->originLpsMm.x, 9.0, 1e-12);
}
