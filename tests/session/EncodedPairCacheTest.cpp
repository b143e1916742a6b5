// EncodedPairCache: hits and misses, the least recently used going first under either bound, and
// concurrent use from a render thread and an encoder thread.

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <thread>

#include "session/EncodedPairCache.hpp"

namespace slabcast::session {
namespace {

std::shared_ptr<const EncodedPair> pairOf(std::size_t leftBytes, std::size_t rightBytes, uint8_t fill = 0) {
    auto p = std::make_shared<EncodedPair>();
    p->left.assign(leftBytes, fill);
    p->right.assign(rightBytes, fill);
    return p;
}

TEST(EncodedPairCacheTest, AStoredPairIsFoundByItsKeyAndNoOtherKeyFindsIt) {
    EncodedPairCache cache;
    const auto pair = pairOf(10, 10);
    cache.put("a|raw", pair);
    EXPECT_EQ(cache.find("a|raw"), pair);
    EXPECT_EQ(cache.find("a|jpeg"), nullptr);
    EXPECT_EQ(cache.find(""), nullptr);
    EXPECT_EQ(cache.entries(), 1u);
    EXPECT_EQ(cache.bytes(), 20u);
}

TEST(EncodedPairCacheTest, TheLeastRecentlyUsedGoesFirstWhenEntriesRunOut) {
    EncodedPairCache cache(1000, 3);
    cache.put("a", pairOf(1, 1));
    cache.put("b", pairOf(1, 1));
    cache.put("c", pairOf(1, 1));
    ASSERT_NE(cache.find("a"), nullptr);  // a is now the most recent; b the least
    cache.put("d", pairOf(1, 1));
    EXPECT_EQ(cache.entries(), 3u);
    EXPECT_EQ(cache.find("b"), nullptr);
    EXPECT_NE(cache.find("a"), nullptr);
    EXPECT_NE(cache.find("c"), nullptr);
    EXPECT_NE(cache.find("d"), nullptr);
    EXPECT_EQ(cache.bytes(), 6u);
}

TEST(EncodedPairCacheTest, TheByteBoundDropsTheOldestUntilItHolds) {
    EncodedPairCache cache(100, 32);
    cache.put("a", pairOf(20, 20));  // 40
    cache.put("b", pairOf(20, 20));  // 80
    cache.put("c", pairOf(15, 15));  // 110: a goes
    EXPECT_EQ(cache.find("a"), nullptr);
    EXPECT_NE(cache.find("b"), nullptr);
    EXPECT_NE(cache.find("c"), nullptr);
    EXPECT_EQ(cache.bytes(), 70u);
    // A pair over the bound on its own is not kept, and takes everything older with it.
    cache.put("huge", pairOf(80, 30));
    EXPECT_EQ(cache.find("huge"), nullptr);
    EXPECT_EQ(cache.entries(), 0u);
    EXPECT_EQ(cache.bytes(), 0u);
}

TEST(EncodedPairCacheTest, APairHandedOutStaysValidAfterItIsEvicted) {
    EncodedPairCache cache(1000, 1);
    cache.put("a", pairOf(5, 5, 7));
    const auto held = cache.find("a");
    cache.put("b", pairOf(5, 5, 9));
    ASSERT_EQ(cache.find("a"), nullptr);
    ASSERT_NE(held, nullptr);
    EXPECT_EQ(held->left.at(4), 7);
}

TEST(EncodedPairCacheTest, ARenderThreadAndAnEncoderThreadUseItAtOnce) {
    EncodedPairCache cache(1 << 20, 8);
    constexpr int N = 2000;
    std::thread encoder([&] {
        for (int i = 0; i < N; ++i) {
            cache.put("k" + std::to_string(i % 16), pairOf(16, 16, static_cast<uint8_t>(i % 16)));
        }
    });
    int hits = 0;
    for (int i = 0; i < N; ++i) {
        if (const auto p = cache.find("k" + std::to_string(i % 16))) {
            EXPECT_EQ(p->left.front(), static_cast<uint8_t>(i % 16));  // a key always finds its own pair
            ++hits;
        }
    }
    encoder.join();
    EXPECT_LE(cache.entries(), 8u);
    EXPECT_EQ(cache.bytes(), cache.entries() * 32u);
    EXPECT_GE(hits, 0);
}

}  // namespace
}  // namespace slabcast::session
