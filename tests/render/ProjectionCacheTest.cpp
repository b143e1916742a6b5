// The projection cache's bookkeeping (no GL): keys ignore only the window, least recent goes first,
// textures of evicted entries are reused when the size fits and released otherwise.
#include <gtest/gtest.h>

#include "render/gl/ProjectionCache.hpp"

using slabcast::proto::View;
using slabcast::render::gl::ProjectionCache;
using slabcast::render::gl::ProjectionKey;

TEST(ProjectionCacheTest, KeyIgnoresOnlyTheWindow) {
    View a = View::defaults(), b = a;
    b.window = {123, 45};
    EXPECT_EQ(ProjectionKey::of(1, a), ProjectionKey::of(1, b));
    EXPECT_FALSE(ProjectionKey::of(1, a) == ProjectionKey::of(2, a));
    b.image.bits = 16;
    EXPECT_FALSE(ProjectionKey::of(1, a) == ProjectionKey::of(1, b));
    b = a;
    b.depthFalloffPerMm = 0.1;
    EXPECT_FALSE(ProjectionKey::of(1, a) == ProjectionKey::of(1, b));
}

TEST(ProjectionCacheTest, LeastRecentIsEvictedAndItsTextureReused) {
    ProjectionCache cache(2, 1u << 30);
    std::vector<unsigned> released;
    View v = View::defaults();
    auto key = [&](double centre) {
        View w = v;
        w.slab.centerMm = centre;
        return ProjectionKey::of(1, w);
    };
    cache.insert(key(1), 10, 10, released).texture = 11;
    cache.insert(key(2), 10, 10, released).texture = 22;
    ASSERT_NE(cache.find(key(1)), nullptr);  // 1 is now the most recent
    auto& third = cache.insert(key(3), 10, 10, released);
    EXPECT_EQ(third.texture, 22u);  // 2's texture, same size
    EXPECT_TRUE(released.empty());
    EXPECT_EQ(cache.find(key(2)), nullptr);
    EXPECT_NE(cache.find(key(1)), nullptr);
    // Another size: the evicted texture cannot be reused, so it is released.
    auto& fourth = cache.insert(key(4), 20, 10, released);
    EXPECT_EQ(fourth.texture, 0u);
    EXPECT_EQ(released, std::vector<unsigned>{22u});
    cache.clear(released);
    EXPECT_EQ(cache.size(), 0u);
    EXPECT_EQ(released.size(), 2u);  // 22, then 11 (fourth had none)
}

TEST(ProjectionCacheTest, ByteBudgetKeepsAtLeastTheNewest) {
    ProjectionCache cache(8, 100 * 100 * 8);  // room for one 100x100 entry besides the newest
    std::vector<unsigned> released;
    View v = View::defaults();
    for (int i = 0; i < 4; ++i) {
        v.slab.centerMm = i;
        cache.insert(ProjectionKey::of(1, v), 100, 100, released).texture = 100 + i;
    }
    EXPECT_EQ(cache.size(), 2u);
    // A huge newest entry stays; the older ones within the budget beside it too.
    v.image.width = 5000;
    cache.insert(ProjectionKey::of(1, v), 5000, 5000, released);
    EXPECT_EQ(cache.size(), 2u);
    // A second huge one pushes out everything else.
    v.image.height = 5000;
    cache.insert(ProjectionKey::of(1, v), 5000, 5000, released);
    EXPECT_EQ(cache.size(), 1u);
}
