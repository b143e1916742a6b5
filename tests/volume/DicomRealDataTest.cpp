// Real DICOM from pydicom's test files (tests/support/fetch-test-data.sh puts them in tests/data).
// Skipped, with a message, where the data has not been fetched.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "VolumeTestSupport.hpp"
#include "volume/VolumeLoader.hpp"

using namespace slabcast::volume;
using namespace slabcast::volume::test;
using slabcast::proto::ErrorCode;

namespace {

const std::filesystem::path FILES = std::filesystem::path(SLABCAST_TEST_DATA_DIR) / "pydicom" / "test_files";

#define REQUIRE_TEST_DATA()                                                                      \
    do {                                                                                         \
        if (!std::filesystem::exists(FILES / "CT_small.dcm")) {                                  \
            GTEST_SKIP() << "no real DICOM test data in " << FILES                               \
                         << ": run tests/support/fetch-test-data.sh " << SLABCAST_TEST_DATA_DIR; \
        }                                                                                        \
    } while (false)

std::string path(const std::string& relative) {
    return (FILES / relative).string();
}

}  // namespace

TEST(DicomRealData, CtSmallIsOneSliceWithPlausibleHu) {
    REQUIRE_TEST_DATA();
    auto v = loadVolume(path("CT_small.dcm"));
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ((*v)->dims, glm::ivec3(128, 128, 1));
    EXPECT_EQ((*v)->modality, "CT");
    const auto [lo, hi] = std::minmax_element((*v)->hu.begin(), (*v)->hu.end());
    // Measured: -896 .. 1167 HU (rescale intercept -1024 applied).
    EXPECT_LT(*lo, -500);
    EXPECT_GT(*hi, 500);
    EXPECT_EQ(*lo, -896);
    EXPECT_EQ(*hi, 1167);
    EXPECT_NEAR((*v)->spacingMm.x, 0.661468, 1e-5);
}

TEST(DicomRealData, Ct5nSlicesFollowPositionsNotNames) {
    REQUIRE_TEST_DATA();
    const std::string dir = path("dicomdirtests/98892001/CT5N");
    auto v = loadVolume(dir);
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ((*v)->dims, glm::ivec3(16, 16, 5));
    // Positions (z): 3353 -1.2375, 3023 1.262, 2693 3.763, 2392 6.263, 2062 8.7625: the names run the
    // other way. The mean step over the positions is exactly 2.5 mm.
    EXPECT_NEAR((*v)->originLpsMm.z, -1.2375, 1e-6);
    EXPECT_NEAR((*v)->spacingMm.z, 2.5, 1e-6);
    const std::vector<std::string> byPosition{"3353", "3023", "2693", "2392", "2062"};
    const std::size_t perSlice = 16 * 16;
    for (std::size_t k = 0; k < byPosition.size(); ++k) {
        auto slice = loadVolume(dir + "/" + byPosition[k]);
        ASSERT_TRUE(slice) << slice.error().message;
        ASSERT_EQ((*slice)->hu.size(), perSlice);
        EXPECT_TRUE(std::equal((*slice)->hu.begin(), (*slice)->hu.end(), (*v)->hu.begin() + k * perSlice))
            << "slice " << k << " is not " << byPosition[k];
        EXPECT_NEAR((*slice)->originLpsMm.z, (*v)->originLpsMm.z + 2.5 * static_cast<double>(k), 0.002);
    }
}

TEST(DicomRealData, Ct2IrregularGapIsAnErrorNamingFilesAndGaps) {
    REQUIRE_TEST_DATA();
    // Positions (z): 17106 -99.48, 17136 103.02, 17166 104.27, 17196 105.52: a 202.5 mm jump, then
    // 1.25 mm steps. slabcast refuses rather than interpolating or dropping a slice.
    auto v = loadVolume(path("dicomdirtests/77654033/CT2"));
    ASSERT_FALSE(v);
    EXPECT_EQ(v.error().code, ErrorCode::CorruptData);
    const std::string& m = v.error().message;
    for (const char* part :
         {"irregular slice spacing", "17106", "17136", "17166", "202.500 mm", "1.250 mm"}) {
        EXPECT_NE(m.find(part), std::string::npos) << part << " not in: " << m;
    }
}

TEST(DicomRealData, TruncatedPixelDataIsAnError) {
    REQUIRE_TEST_DATA();
    expectLoadError(path("MR_truncated.dcm"), ErrorCode::CorruptData, {"pixel data cut short"});
}

TEST(DicomRealData, FolderOfDicomdirsIsAnErrorNotACrash) {
    REQUIRE_TEST_DATA();
    // DICOMDIR-nooffset makes GDCM abort on an assertion if it is ever handed to it.
    std::vector<std::string> warnings;
    LoadOptions o = warningsInto(warnings);
    expectLoadError(path("dicomdirtests"), ErrorCode::NotFound, {}, o);
    EXPECT_TRUE(std::any_of(warnings.begin(), warnings.end(), [](const std::string& w) {
        return w.find("DICOMDIR-nooffset: a DICOMDIR") != std::string::npos;
    }));
}

TEST(DicomRealData, EveryPydicomTestFileLoadsOrFailsCleanly) {
    REQUIRE_TEST_DATA();
    int loaded = 0;
    int refused = 0;
    for (const auto& entry : std::filesystem::directory_iterator(FILES)) {
        if (!entry.is_regular_file()) {
            continue;
        }
        auto v = loadVolume(entry.path().string());
        if (v) {
            ++loaded;
            EXPECT_EQ((*v)->hu.size(), (*v)->voxelCount()) << entry.path();
        } else {
            ++refused;
            EXPECT_FALSE(v.error().message.empty());
        }
    }
    EXPECT_GT(loaded, 3);
    EXPECT_GT(refused, 3);
}

TEST(DicomRealData, FilesCutShortAnywhereNeverCrash) {
    REQUIRE_TEST_DATA();
    // Each of these made Debian's GDCM abort on an assertion when cut short, before checkDicomFile:
    // explicit little endian, deflated, RLE and JPEG 2000 encapsulated.
    TempDir dir;
    const std::string cut = dir / "cut.dcm";
    for (const char* name : {"CT_small.dcm", "image_dfl.dcm", "MR_small_RLE.dcm", "JPEG2000.dcm"}) {
        std::ifstream in(path(name), std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        ASSERT_FALSE(bytes.empty()) << name;
        for (std::size_t n = 0; n + 1 < bytes.size(); n += 53) {
            std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(n));
            auto v = loadVolume(cut);
            EXPECT_FALSE(v) << name << " cut to " << n << " bytes loaded";
        }
    }
}
