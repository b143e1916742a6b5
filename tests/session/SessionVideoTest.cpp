// A session's h264 stream (session/SessionVideo.hpp): the bitrate its link allows, the first frame an
// IDR, a client's keyframe requests served at most one a keyframe_interval_ms, an IDR at once after a
// lost frame, and a smaller pair (a scaled ladder step) upscaled to the stream's size (no new IDR).

#include <gtest/gtest.h>

#include <chrono>

#include "session/SessionVideo.hpp"

namespace slabcast::session {
namespace {

payload::StereoPair pairOf(int size, int shade) {
    payload::GreyImage eye{size, size, 8, std::vector<uint16_t>(static_cast<std::size_t>(size) * size)};
    for (std::size_t i = 0; i < eye.pixels.size(); ++i) {
        eye.pixels[i] = static_cast<uint16_t>((i * 7 + static_cast<std::size_t>(shade)) % 256);
    }
    return {eye, eye};
}

TEST(SessionVideoTest, TheBitrateFollowsTheLinkWithinItsBounds) {
    EXPECT_EQ(SessionVideo::bitrateKbps(0), SessionVideo::DEFAULT_KBPS);
    // 2 Mbit/s: 0.85 of it asked of x264.
    EXPECT_EQ(SessionVideo::bitrateKbps(250000), 1700);
    EXPECT_EQ(SessionVideo::bitrateKbps(1000), SessionVideo::MIN_KBPS);
    EXPECT_EQ(SessionVideo::bitrateKbps(1e9), SessionVideo::MAX_KBPS);
}

TEST(SessionVideoTest, KeyframesComeFirstOnRequestAtMostOnceAnIntervalAndAfterALoss) {
    SessionVideo video;
    const auto start = std::chrono::steady_clock::now();
    auto first = video.encode(pairOf(64, 0), false, 1000, 0, 64, 64);
    ASSERT_TRUE(first) << first.error().message;
    EXPECT_TRUE(first->keyframe);
    // A request within the interval of the last IDR waits; a spam of them is one request.
    for (int i = 0; i < 50; ++i) {
        video.requestKeyframe();
    }
    auto second = video.encode(pairOf(64, 1), false, 1000, 0, 64, 64);
    ASSERT_TRUE(second);
    if (std::chrono::steady_clock::now() - start < SessionVideo::keyframeInterval()) {
        EXPECT_FALSE(second->keyframe);
    }
    // A lost frame: an IDR at once, whatever the interval.
    video.droppedFrame();
    auto third = video.encode(pairOf(64, 2), false, 1000, 0, 64, 64);
    ASSERT_TRUE(third);
    EXPECT_TRUE(third->keyframe);
    // The pending request was served by that IDR.
    auto fourth = video.encode(pairOf(64, 3), false, 1000, 0, 64, 64);
    ASSERT_TRUE(fourth);
    EXPECT_FALSE(fourth->keyframe);
    EXPECT_EQ(video.keyframes(), 2u);
}

TEST(SessionVideoTest, ASmallerPairIsUpscaledToTheStreamsSizeWithoutANewKeyframe) {
    SessionVideo video;
    auto full = video.encode(pairOf(64, 0), false, 1000, 0, 64, 64);
    ASSERT_TRUE(full && full->keyframe);
    auto half = video.encode(pairOf(32, 0), false, 1000, 0, 64, 64);
    ASSERT_TRUE(half) << half.error().message;
    EXPECT_FALSE(half->keyframe);
    EXPECT_EQ(video.keyframes(), 1u);
}

}  // namespace
}  // namespace slabcast::session
