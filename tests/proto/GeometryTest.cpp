#include <gtest/gtest.h>

#include "slabcast/proto/Geometry.hpp"

using namespace slabcast::proto;

TEST(Geometry, PaperSlabHas45Planes) {
    View v = View::defaults();
    v.slab.thicknessMm = 37.5;
    const VolumeShape shape{{512, 512, 100}, {0.7, 0.7, 2.5}};
    EXPECT_EQ(slabPlanes(v, shape).count, 45);
}
