#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "slabcast/proto/ViewCodec.hpp"

using namespace slabcast::proto;

TEST(ViewCodec, DefaultsComeFromTheSchema) {
    const View& v = View::defaults();
    EXPECT_EQ(v.window.level, -600);
    EXPECT_EQ(v.window.width, 1500);
    EXPECT_FALSE(v.slab.thicknessMm.has_value());
    EXPECT_EQ(v.slab.samplesPerSlice, 3);
    EXPECT_EQ(v.mode, ProjectionMode::Mip);
    EXPECT_EQ(v.stereo.parallaxDeg, 1);
    EXPECT_EQ(v.stereo.distanceMm, 600);
    EXPECT_EQ(v.zoom, 1);
    EXPECT_EQ(v.image.width, 512);
    EXPECT_EQ(v.image.height, 512);
    EXPECT_EQ(v.image.bits, 8);
}
