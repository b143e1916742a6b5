// The DICOM series loader on series written here with GDCM: slice order from positions, rescale and
// storage formats, every orientation, and every way a folder can be wrong.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "TestDicomWriter.hpp"
#include "VolumeTestSupport.hpp"
#include "volume/VolumeLoader.hpp"

using namespace slabcast::volume;
using namespace slabcast::volume::test;
using slabcast::proto::ErrorCode;

namespace {

struct Collected {
    std::vector<std::string> warnings;
    std::vector<std::pair<double, std::string>> progress;
    LoadOptions options() {
        LoadOptions o;
        o.warn = [this](const std::string& m) { warnings.push_back(m); };
        o.progress = [this](double f, const std::string& what) { progress.emplace_back(f, what); };
        return o;
    }
    bool warned(const std::string& part) const {
        return std::any_of(warnings.begin(), warnings.end(),
                           [&](const std::string& w) { return w.find(part) != std::string::npos; });
    }
};

bool containsPatientData(const std::string& text) {
    return text.find("SECRETNAME") != std::string::npos || text.find(FAKE_PATIENT_ID) != std::string::npos ||
           text.find(FAKE_BIRTH_DATE) != std::string::npos;
}

// The standard axial layout (i left, j posterior, k superior) of a 6 x 5 x 7 truth.
Volume axialTruth() {
    return makeTruth({6, 5, 7}, {0.8, 0.6, 2.5}, {-20.0, 11.5, -100.0});
}

}  // namespace

TEST(DicomSeriesLoader, OrdersSlicesByPositionNotFileNameOrInstanceNumber) {
    TempDir dir;
    const Volume truth = axialTruth();
    // File names sort in a shuffled order and instance numbers run backwards.
    const std::vector<std::string> names{"c.dcm", "a.dcm", "g.dcm", "e.dcm", "b.dcm", "f.dcm", "d.dcm"};
    const std::vector<int> instances{7, 6, 5, 4, 3, 2, 1};
    writeDicomSeries(dir.path(), layOut(truth, {}), {}, names, instances);

    Collected c;
    auto v = loadVolume(dir.path().string(), c.options());
    ASSERT_TRUE(v) << v.error().message;
    expectSameGrid(truth, **v);
    EXPECT_EQ((*v)->name, "Series 3 CT 6x5x7");
    EXPECT_EQ((*v)->modality, "CT");
    EXPECT_TRUE(c.warnings.empty()) << c.warnings.front();
}

TEST(DicomSeriesLoader, SpacingComesFromPositionsNotSliceThickness) {
    TempDir dir;
    const Volume truth = makeTruth({3, 3, 4}, {1.0, 1.0, 1.25}, {0, 0, 10});
    writeDicomSeries(dir.path(), layOut(truth, {}));  // SliceThickness is written as 99
    auto v = loadVolume(dir.path().string());
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_NEAR((*v)->spacingMm.z, 1.25, 1e-9);
}

TEST(DicomSeriesLoader, EveryOrientationLoadsToTheCanonicalGrid) {
    const Volume truth = makeTruth({4, 3, 5}, {0.7, 0.9, 2.0}, {-5.0, 8.0, 40.0});
    for (const FileLayout& layout : allLayouts()) {
        SCOPED_TRACE("layout axes " + std::to_string(layout.axis[0]) + std::to_string(layout.axis[1]) +
                     std::to_string(layout.axis[2]) + " reversed " + std::to_string(layout.reversed[0]) +
                     std::to_string(layout.reversed[1]) + std::to_string(layout.reversed[2]));
        TempDir dir;
        writeDicomSeries(dir.path(), layOut(truth, layout));
        expectLoadsAs(truth, dir.path().string());
    }
}

TEST(DicomSeriesLoader, RowDirectionMinusXIsFlipped) {
    TempDir dir;
    const Volume truth = axialTruth();
    FileLayout layout;
    layout.reversed = {true, false, false};  // row direction (-1, 0, 0): columns run to the patient's right
    const FileGrid g = layOut(truth, layout);
    ASSERT_LT(g.stepLpsMm[0].x, 0.0);
    writeDicomSeries(dir.path(), g);
    expectLoadsAs(truth, dir.path().string());
}

TEST(DicomSeriesLoader, AppliesRescaleSlopeAndIntercept) {
    TempDir dir;
    const Volume truth = axialTruth();
    DicomSliceSpec base;
    base.slope = 0.5;
    base.intercept = -1024;
    base.isSigned = false;  // stored = 2 (HU + 1024): 48 .. 1000, unsigned
    const auto files = writeDicomSeries(dir.path(), layOut(truth, {}), base);
    expectLoadsAs(truth, dir.path().string());
}

TEST(DicomSeriesLoader, MasksUnusedHighBitsOfUnsignedStorage) {
    TempDir dir;
    DicomSliceSpec s;
    s.isSigned = false;
    s.bitsStored = 12;
    s.intercept = -1024;
    s.stored.assign(20, 1000);
    s.stored[3] = 1000 | 0xe000;  // overlay bits above BitsStored must be ignored
    s.stored[4] = 4095;
    writeDicomSlice(dir / "one.dcm", s);
    auto v = loadVolume(dir / "one.dcm");
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ((*v)->dims, glm::ivec3(5, 4, 1));
    EXPECT_EQ((*v)->hu[3], 1000 - 1024);
    EXPECT_EQ((*v)->hu[4], 4095 - 1024);
    EXPECT_EQ((*v)->hu[0], 1000 - 1024);
}

TEST(DicomSeriesLoader, SignExtendsSignedBitsStored) {
    TempDir dir;
    DicomSliceSpec s;
    s.isSigned = true;
    s.bitsStored = 12;
    s.stored.assign(20, 0);
    s.stored[0] = 0x0ffb;  // -5 in 12 bits, high bits clear as some scanners write it
    s.stored[1] = 0xfffb;  // -5 already sign-extended
    s.stored[2] = 0x07ff;  // 2047, the largest 12-bit value
    writeDicomSlice(dir / "one.dcm", s);
    auto v = loadVolume(dir / "one.dcm");
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ((*v)->hu[0], -5);
    EXPECT_EQ((*v)->hu[1], -5);
    EXPECT_EQ((*v)->hu[2], 2047);
}

TEST(DicomSeriesLoader, ClampsOutsideInt16WithOneWarning) {
    TempDir dir;
    DicomSliceSpec s;
    s.isSigned = false;
    s.slope = 2.0;  // 65535 * 2 is far above int16
    s.stored.assign(20, 10);
    s.stored[0] = 65535;
    s.stored[1] = 40000;
    writeDicomSlice(dir / "one.dcm", s);
    Collected c;
    auto v = loadVolume(dir / "one.dcm", c.options());
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ((*v)->hu[0], 32767);
    EXPECT_EQ((*v)->hu[1], 32767);
    EXPECT_EQ((*v)->hu[2], 20);
    EXPECT_EQ(c.warnings.size(), 1u);
    EXPECT_TRUE(c.warned("2 voxel values outside int16"));
}

TEST(DicomSeriesLoader, RefusesAnObliqueSeriesNamingTheAngle) {
    const Volume truth = axialTruth();
    for (double deg : {2.0, 5.0}) {
        TempDir dir;
        FileGrid g = layOut(truth, {});
        const double r = deg * M_PI / 180.0;
        const glm::dvec3 row{std::cos(r), std::sin(r), 0};
        const glm::dvec3 col{-std::sin(r), std::cos(r), 0};
        g.stepLpsMm[0] = row * truth.spacingMm.x;
        g.stepLpsMm[1] = col * truth.spacingMm.y;
        writeDicomSeries(dir.path(), g);
        auto v = loadVolume(dir.path().string());
        if (deg < 3.0) {
            ASSERT_TRUE(v) << v.error().message;  // within the tolerance: taken as axis-aligned
            EXPECT_EQ((*v)->dims, truth.dims);
            continue;
        }
        ASSERT_FALSE(v);
        EXPECT_EQ(v.error().code, ErrorCode::Unsupported);
        EXPECT_NE(v.error().message.find("oblique"), std::string::npos) << v.error().message;
        EXPECT_NE(v.error().message.find("5.0 deg"), std::string::npos) << v.error().message;
        EXPECT_NE(v.error().message.find(dir.path().string()), std::string::npos) << v.error().message;
    }
}

TEST(DicomSeriesLoader, RefusesAGantryTiltedStack) {
    TempDir dir;
    FileGrid g = layOut(axialTruth(), {});
    g.stepLpsMm[2] = {0.0, 2.5 * std::tan(10 * M_PI / 180.0), 2.5};  // each slice shifted along y
    writeDicomSeries(dir.path(), g);
    expectLoadError(dir.path().string(), ErrorCode::Unsupported, {"axis k is 10.0 deg"});
}

TEST(DicomSeriesLoader, IrregularGapIsAnErrorNamingFilesAndGaps) {
    TempDir dir;
    const Volume truth = makeTruth({3, 3, 4});
    FileGrid g = layOut(truth, {});
    std::vector<std::string> names{"s0.dcm", "s1.dcm", "s2.dcm", "s3.dcm"};
    const auto files = writeDicomSeries(dir.path(), g, {}, names);
    // Move the last slice one more gap up: 2.5, 2.5, 5.0 mm.
    DicomSliceSpec last;
    last.rows = 3;
    last.columns = 3;
    last.pixelSpacingMm = {truth.spacingMm.y, truth.spacingMm.x};
    last.positionLpsMm = g.originLpsMm + glm::dvec3(0, 0, 4 * 2.5);
    last.stored.assign(9, 0);
    writeDicomSlice(files[3], last);
    auto v = loadVolume(dir.path().string());
    ASSERT_FALSE(v);
    EXPECT_EQ(v.error().code, ErrorCode::CorruptData);
    const std::string& m = v.error().message;
    for (const char* part : {"irregular", "s1.dcm", "s2.dcm", "s3.dcm", "2.500 mm", "5.000 mm"}) {
        EXPECT_NE(m.find(part), std::string::npos) << part << " not in: " << m;
    }
}

TEST(DicomSeriesLoader, TwoSlicesAtOnePositionIsAnError) {
    TempDir dir;
    const auto files = writeDicomSeries(dir.path(), layOut(makeTruth({3, 3, 3}), {}));
    std::filesystem::copy_file(files[1], dir / "copy.dcm");
    expectLoadError(dir.path().string(), ErrorCode::CorruptData, {"same position"});
}

TEST(DicomSeriesLoader, MixedSeriesLoadsTheLargestWithAWarning) {
    TempDir dir;
    const Volume big = makeTruth({4, 4, 5});
    writeDicomSeries(dir.path(), layOut(big, {}));
    DicomSliceSpec other;
    other.seriesUid = "1.2.826.0.1.3680043.9.7777.2";
    other.seriesNumber = "9";
    writeDicomSeries(dir.path(), layOut(makeTruth({4, 4, 2}), {}), other, {"other0.dcm", "other1.dcm"});
    Collected c;
    auto v = loadVolume(dir.path().string(), c.options());
    ASSERT_TRUE(v) << v.error().message;
    expectSameGrid(big, **v);
    ASSERT_EQ(c.warnings.size(), 1u);
    EXPECT_TRUE(c.warned("5 slices")) << c.warnings[0];
    EXPECT_TRUE(c.warned("series 9 CT axial: 2 slices")) << c.warnings[0];
}

TEST(DicomSeriesLoader, LocalizerInTheSameSeriesIsLeftOut) {
    TempDir dir;
    const Volume axial = makeTruth({4, 4, 5});
    writeDicomSeries(dir.path(), layOut(axial, {}));
    DicomSliceSpec localizer;  // same series UID, coronal
    localizer.rows = 4;
    localizer.columns = 4;
    localizer.colDir = {0, 0, -1};
    localizer.stored.assign(16, 0);
    writeDicomSlice(dir / "scout.dcm", localizer);
    Collected c;
    auto v = loadVolume(dir.path().string(), c.options());
    ASSERT_TRUE(v) << v.error().message;
    expectSameGrid(axial, **v);
    EXPECT_TRUE(c.warned("coronal: 1 slice"));
}

TEST(DicomSeriesLoader, DifferingSliceSizeIsAnErrorNamingTheFile) {
    TempDir dir;
    writeDicomSeries(dir.path(), layOut(makeTruth({4, 4, 3}), {}));
    DicomSliceSpec odd;
    odd.rows = 4;
    odd.columns = 6;
    odd.positionLpsMm = {0, 0, 7.5};
    odd.stored.assign(24, 0);
    writeDicomSlice(dir / "wide.dcm", odd);
    expectLoadError(dir.path().string(), ErrorCode::CorruptData, {"wide.dcm is 6x4"});
}

TEST(DicomSeriesLoader, NonDicomFilesAreSkippedWithAWarning) {
    TempDir dir;
    const Volume truth = makeTruth({3, 3, 3});
    writeDicomSeries(dir.path(), layOut(truth, {}));
    std::ofstream(dir / "notes.txt") << "not a DICOM file, just some text that is long enough to look at\n";
    std::ofstream(dir / "empty.dcm");
    Collected c;
    expectLoadsAs(truth, dir.path().string(), c.options());
    EXPECT_TRUE(c.warned("notes.txt: not a DICOM file"));
    EXPECT_TRUE(c.warned("empty.dcm: not a DICOM file"));
}

TEST(DicomSeriesLoader, FolderWithoutSlicesIsAnError) {
    TempDir dir;
    std::ofstream(dir / "readme.txt") << "nothing here\n";
    expectLoadError(dir.path().string(), ErrorCode::NotFound, {"no DICOM image slices"});
}

TEST(DicomSeriesLoader, TruncatedSliceIsAnErrorNamingTheFile) {
    TempDir dir;
    const auto files = writeDicomSeries(dir.path(), layOut(makeTruth({8, 8, 3}), {}));
    std::filesystem::resize_file(files[1], std::filesystem::file_size(files[1]) - 20);
    expectLoadError(dir.path().string(), ErrorCode::CorruptData, {"slice1.dcm", "pixel data cut short"});
}

TEST(DicomSeriesLoader, NeverCrashesOnAFileCutShortAnywhere) {
    TempDir dir;
    const auto files = writeDicomSeries(dir.path(), layOut(makeTruth({8, 8, 1}), {}));
    std::ifstream in(files[0], std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::size_t n = 0; n < bytes.size(); n += 3) {
        const std::string cut = dir / "cut.dcm";
        std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(n));
        auto v = loadVolume(cut);
        EXPECT_FALSE(v) << "a file cut at " << n << " of " << bytes.size() << " bytes loaded";
    }
}

TEST(DicomSeriesLoader, MissingPixelDataIsAnErrorNamingTheFile) {
    TempDir dir;
    const auto files = writeDicomSeries(dir.path(), layOut(makeTruth({3, 3, 2}), {}));
    DicomSliceSpec s;
    s.rows = 3;
    s.columns = 3;
    s.positionLpsMm = {0, 0, 5.0};
    s.writePixelData = false;
    writeDicomSlice(dir / "nopixels.dcm", s);
    expectLoadError(dir.path().string(), ErrorCode::CorruptData, {"nopixels.dcm"});
}

TEST(DicomSeriesLoader, OtherModalityLoadsWithAWarning) {
    TempDir dir;
    DicomSliceSpec mr;
    mr.modality = "MR";
    writeDicomSeries(dir.path(), layOut(makeTruth({3, 3, 2}), {}), mr);
    Collected c;
    auto v = loadVolume(dir.path().string(), c.options());
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ((*v)->modality, "MR");
    EXPECT_TRUE(c.warned("modality is MR"));
}

TEST(DicomSeriesLoader, ReportsProgressPerSlice) {
    TempDir dir;
    writeDicomSeries(dir.path(), layOut(makeTruth({3, 3, 6}), {}));
    Collected c;
    auto v = loadVolume(dir.path().string(), c.options());
    ASSERT_TRUE(v) << v.error().message;
    ASSERT_FALSE(c.progress.empty());
    for (std::size_t n = 1; n < c.progress.size(); ++n) {
        EXPECT_GE(c.progress[n].first, c.progress[n - 1].first);
    }
    EXPECT_DOUBLE_EQ(c.progress.back().first, 1.0);
    const auto has = [&](const std::string& what) {
        return std::any_of(c.progress.begin(), c.progress.end(),
                           [&](const auto& p) { return p.second == what; });
    };
    EXPECT_TRUE(has("reading slice 1 of 6"));
    EXPECT_TRUE(has("reading slice 6 of 6"));
}

TEST(DicomSeriesLoader, NoPatientIdentifierInAnyMessageOrName) {
    TempDir dir;
    DicomSliceSpec mr;
    mr.modality = "MR";
    writeDicomSeries(dir.path(), layOut(makeTruth({3, 3, 3}), {}), mr);
    DicomSliceSpec other = mr;
    other.seriesUid = "1.2.826.0.1.3680043.9.7777.5";
    writeDicomSeries(dir.path(), layOut(makeTruth({3, 3, 1}), {}), other, {"x.dcm"});
    std::ofstream(dir / "junk.bin") << "junk";
    Collected c;
    auto v = loadVolume(dir.path().string(), c.options());
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_GE(c.warnings.size(), 3u);
    EXPECT_FALSE(containsPatientData((*v)->name)) << (*v)->name;
    for (const auto& w : c.warnings) {
        EXPECT_FALSE(containsPatientData(w)) << w;
    }
    // And in an error.
    std::filesystem::resize_file(dir / "x.dcm", 300);
    auto broken = loadVolume(dir.path().string(), c.options());
    ASSERT_FALSE(broken);
    EXPECT_FALSE(containsPatientData(broken.error().message)) << broken.error().message;
}

TEST(DicomSeriesLoader, PixelDataShorterThanTheImageIsAnError) {
    TempDir dir;
    DicomSliceSpec s;  // 5 x 4 pixels declared
    s.stored.assign(10, 0);
    writeDicomSlice(dir / "short.dcm", s);
    expectLoadError(dir / "short.dcm", ErrorCode::CorruptData, {"short.dcm"});
}
