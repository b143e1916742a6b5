// "phantom" source strings: sizes, seeds and every malformed spec.
#include <string>

#include <gtest/gtest.h>

#include "volume/ChestPhantom.hpp"
#include "volume/PhantomSpec.hpp"
#include "volume/VolumeLoader.hpp"

using namespace slabcast::volume;
using slabcast::proto::ErrorCode;

TEST(PhantomSpec, PlainPhantomIsTheDefault) {
    auto o = parsePhantomSpec("phantom");
    ASSERT_TRUE(o) << o.error().message;
    EXPECT_EQ(o->dims, glm::ivec3(512, 512, 100));
    EXPECT_EQ(o->seed, PhantomOptions{}.seed);
}

TEST(PhantomSpec, SizeAndSeed) {
    auto o = parsePhantomSpec("phantom:16x24x4");
    ASSERT_TRUE(o) << o.error().message;
    EXPECT_EQ(o->dims, glm::ivec3(16, 24, 4));
    EXPECT_EQ(o->seed, PhantomOptions{}.seed);
    EXPECT_DOUBLE_EQ(o->spacingMm.x, 0.7 * 512 / 16);  // the default box, 358.4 mm wide
    EXPECT_DOUBLE_EQ(o->spacingMm.z, 2.5 * 100 / 4);
    auto s = parsePhantomSpec("phantom:16x24x4:4000000000");
    ASSERT_TRUE(s) << s.error().message;
    EXPECT_EQ(s->seed, 4000000000u);
}

TEST(PhantomSpec, NoiseKinds) {
    auto white = parsePhantomSpec("phantom:16x24x4:3:white");
    ASSERT_TRUE(white) << white.error().message;
    EXPECT_EQ(white->noise, PhantomNoise::White);
    EXPECT_EQ(white->seed, 3u);
    auto kernel = parsePhantomSpec("phantom:16x24x4:3:kernel");
    ASSERT_TRUE(kernel) << kernel.error().message;
    EXPECT_EQ(kernel->noise, PhantomNoise::Kernel);
    EXPECT_GT(kernel->noiseHu, 0);
    auto none = parsePhantomSpec("phantom:16x24x4:3:none");
    ASSERT_TRUE(none) << none.error().message;
    EXPECT_EQ(none->noiseHu, 0);
}

TEST(PhantomSpec, BadSpecsSayWhatIsWrong) {
    const struct {
        const char* spec;
        ErrorCode code;
        const char* part;
    } cases[] = {
        {"phantom:", ErrorCode::BadField, "three numbers"},
        {"phantom:16x16", ErrorCode::BadField, "three numbers"},
        {"phantom:16x16x4x2", ErrorCode::BadField, "three numbers"},
        {"phantom:16xx4", ErrorCode::BadField, "not a whole number"},
        {"phantom:axbxc", ErrorCode::BadField, "'a' is not a whole number"},
        {"phantom:16x16x-4", ErrorCode::BadField, "not a whole number"},
        {"phantom:16x16x4:", ErrorCode::BadField, "seed"},
        {"phantom:16x16x4:-1", ErrorCode::BadField, "seed"},
        {"phantom:16x16x4:5000000000", ErrorCode::BadField, "seed"},
        {"phantom:16x16x4:7:8", ErrorCode::BadField, "noise '8'"},
        {"phantom:16x16x4:x:kernel", ErrorCode::BadField, "seed"},
        {"phantom:0x16x4", ErrorCode::OutOfRange, "size 0 is outside [1, 2048]"},
        {"phantom:16x16x3000", ErrorCode::OutOfRange, "size 3000 is outside [1, 2048]"},
        {"phantom:2048x2048x2048", ErrorCode::TooLarge, "over the limit"},
    };
    for (const auto& c : cases) {
        auto o = parsePhantomSpec(c.spec);
        ASSERT_FALSE(o) << c.spec;
        EXPECT_EQ(o.error().code, c.code) << c.spec;
        EXPECT_NE(o.error().message.find(c.part), std::string::npos) << c.spec << ": " << o.error().message;
        EXPECT_NE(o.error().message.find(c.spec), std::string::npos) << o.error().message;
    }
}

TEST(PhantomSpec, LoadVolumeBuildsTheRequestedPhantom) {
    auto v = loadVolume("phantom:16x16x4");
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_EQ((*v)->dims, glm::ivec3(16, 16, 4));
    EXPECT_EQ((*v)->voxelCount(), (*v)->hu.size());

    auto seeded = loadVolume("phantom:16x16x4:7");
    ASSERT_TRUE(seeded) << seeded.error().message;
    // A sized phantom shows the default chest box on a coarser grid.
    PhantomOptions o;
    o.dims = {16, 16, 4};
    o.seed = 7;
    o.spacingMm = PhantomOptions{}.spacingMm * glm::dvec3(512, 512, 100) / glm::dvec3(16, 16, 4);
    EXPECT_EQ((*seeded)->hu, makeChestPhantom(o).hu);
    EXPECT_EQ((*seeded)->spacingMm, o.spacingMm);

    auto bad = loadVolume("phantom:16x16");
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().code, ErrorCode::BadField);
}
