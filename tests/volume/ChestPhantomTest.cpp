#include <gtest/gtest.h>

#include "volume/ChestPhantom.hpp"

using namespace slabcast::volume;

TEST(ChestPhantom, HasTheRequestedShape) {
    PhantomOptions o;
    o.dims = {32, 32, 8};
    const Volume v = makeChestPhantom(o);
    EXPECT_EQ(v.voxelCount(), 32u * 32u * 8u);
}
