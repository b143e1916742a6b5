// The projection cache's bookkeeping (no renderer): keys ignore only the window, least recent goes
// first, evicted payloads come back to the caller (oldest first), and the byte budget always keeps
// the newest entry.
#include <gtest/gtest.h>

#include "render/ProjectionCache.hpp"

using slabcast::proto::ProjectionMode;
using slabcast::proto::View;
using slabcast::render::projectionCacheable;
using slabcast::render::ProjectionKey;

namespace {

// A payload like a backend's: a handle and a size.
struct TestPayload {
    int handle = 0;
    std::size_t size = 0;
    std::size_t bytes() const { return size; }
};
using Cache = slabcast::render::ProjectionCache<TestPayload>;

ProjectionKey keyAt(double centre) {
    View w = View::defaults();
    w.slab.centerMm = centre;
    return ProjectionKey::of(1, w);
}

}  // namespace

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

TEST(ProjectionCacheTest, OnlyWeightedMipIsNotCacheable) {
    EXPECT_TRUE(projectionCacheable(ProjectionMode::Mip, 0.0));
    EXPECT_FALSE(projectionCacheable(ProjectionMode::Mip, 0.01));
    EXPECT_TRUE(projectionCacheable(ProjectionMode::MinIp, 0.01));
    EXPECT_TRUE(projectionCacheable(ProjectionMode::Mean, 5.0));
}

TEST(ProjectionCacheTest, LeastRecentIsEvictedAndItsPayloadReturned) {
    Cache cache(2, 1u << 30);
    std::vector<TestPayload> evicted;
    cache.insert(keyAt(1), {11, 100}, evicted);
    cache.insert(keyAt(2), {22, 100}, evicted);
    ASSERT_NE(cache.find(keyAt(1)), nullptr);  // 1 is now the most recent
    cache.insert(keyAt(3), {33, 100}, evicted);
    ASSERT_EQ(evicted.size(), 1u);
    EXPECT_EQ(evicted[0].handle, 22);
    EXPECT_EQ(cache.find(keyAt(2)), nullptr);
    ASSERT_NE(cache.find(keyAt(1)), nullptr);
    EXPECT_EQ(cache.find(keyAt(1))->payload.handle, 11);
    EXPECT_EQ(cache.bytes(), 200u);
    evicted.clear();
    cache.erase(keyAt(3), evicted);
    EXPECT_EQ(cache.size(), 1u);
    ASSERT_EQ(evicted.size(), 1u);
    EXPECT_EQ(evicted[0].handle, 33);
    cache.clear(evicted);
    EXPECT_EQ(cache.size(), 0u);
    EXPECT_EQ(evicted.size(), 2u);
}

TEST(ProjectionCacheTest, ByteBudgetKeepsAtLeastTheNewest) {
    Cache cache(8, 80000);  // room for one 80000-byte entry besides the newest
    std::vector<TestPayload> evicted;
    for (int i = 0; i < 4; ++i) {
        cache.insert(keyAt(i), {100 + i, 80000}, evicted);
    }
    EXPECT_EQ(cache.size(), 2u);
    // A huge newest entry stays; the older ones within the budget beside it too.
    cache.insert(keyAt(10), {200, 200000000}, evicted);
    EXPECT_EQ(cache.size(), 2u);
    // A second huge one pushes out everything else.
    cache.insert(keyAt(11), {201, 200000000}, evicted);
    EXPECT_EQ(cache.size(), 1u);
    EXPECT_EQ(evicted.size(), 5u);
}
