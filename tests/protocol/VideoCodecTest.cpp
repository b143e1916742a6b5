// The h264 stream's encoder (x264) and decoder (libavcodec) together: a moving picture through a
// stream and back within a stated error, keyframes where they must be (the first frame, on request,
// a new size), mono and odd sizes, what the decoder refuses (a P-frame with no keyframe before it,
// a truncated frame) and that it starts again at the next keyframe. Also the bench's VP9 stream of the
// same layout (libvpx encodes, libavcodec's vp9 decodes): it round-trips, keyframe first.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "slabcast/payload/VideoDecoder.hpp"
#include "slabcast/payload/VideoEncoder.hpp"
#include "slabcast/payload/Vp9Encoder.hpp"

namespace slabcast::payload {
namespace {

// A smooth picture with edges, shifted by `t` pixels: like a slab drag, not like noise.
GreyImage picture(int width, int height, int t, int eye) {
    GreyImage image{width, height, 8, std::vector<uint16_t>(static_cast<std::size_t>(width) * height)};
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            const double u = x + t + 2 * eye;
            const double r = std::hypot(u - width / 2.0, y - height / 2.0);
            double v = 128 + 60 * std::sin(u / 17.0) * std::cos(y / 23.0);
            if (r < width / 4.0) {
                v = 230 - r;  // a bright disc, a sharp edge
            }
            image.pixels[static_cast<std::size_t>(y) * width + x] =
                static_cast<uint16_t>(std::clamp(v, 0.0, 255.0));
        }
    }
    return image;
}

StereoPair pairAt(int width, int height, int t) {
    return {picture(width, height, t, 0), picture(width, height, t, 1)};
}

double meanError(const GreyImage& a, const GreyImage& b) {
    double sum = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
        sum += std::abs(static_cast<int>(a.pixels[i]) - static_cast<int>(b.pixels[i]));
    }
    return sum / static_cast<double>(a.pixels.size());
}

TEST(VideoCodecTest, AStreamDecodesWithinTwoCountsAndKeyframesComeWhereTheyMust) {
    VideoOptions options;
    options.bitrateKbps = 2000;
    options.reconstruct = true;
    VideoEncoder encoder(options);
    VideoDecoder decoder;
    std::size_t pBytes = 0;
    for (int t = 0; t < 30; ++t) {
        const StereoPair source = pairAt(256, 128, t);
        auto frame = encoder.encode(source, false, t == 20);
        ASSERT_TRUE(frame) << frame.error().message;
        // The first frame and the one asked for are IDRs; no other is.
        EXPECT_EQ(frame->keyframe, t == 0 || t == 20) << "frame " << t;
        pBytes += frame->keyframe ? 0 : frame->bytes.size();
        auto decoded = decoder.decode(frame->bytes, frame->keyframe, 256, 128, false);
        ASSERT_TRUE(decoded) << "frame " << t << ": " << decoded.error().message;
        ASSERT_EQ(decoded->left.width, 256);
        ASSERT_EQ(decoded->right.height, 128);
        // What the client decodes is what the encoder said it would show (the server measures that).
        ASSERT_TRUE(frame->shown);
        EXPECT_EQ(decoded->left.pixels, frame->shown->left.pixels) << "frame " << t;
        EXPECT_EQ(decoded->right.pixels, frame->shown->right.pixels) << "frame " << t;
        if (t >= 5) {
            EXPECT_LE(meanError(decoded->left, source.left), 2.0) << "frame " << t;
            EXPECT_LE(meanError(decoded->right, source.right), 2.0) << "frame " << t;
        }
    }
    EXPECT_GT(pBytes, 0u);
    // A new size is a new stream: its first frame is an IDR, and it decodes at the new size.
    auto bigger = encoder.encode(pairAt(320, 160, 0), false, false);
    ASSERT_TRUE(bigger);
    EXPECT_TRUE(bigger->keyframe);
    auto decoded = decoder.decode(bigger->bytes, true, 320, 160, false);
    ASSERT_TRUE(decoded) << decoded.error().message;
    EXPECT_LE(meanError(decoded->left, picture(320, 160, 0, 0)), 3.0);
}

TEST(VideoCodecTest, MonoAndOddSizesAreCroppedBack) {
    VideoEncoder encoder;
    VideoDecoder decoder;
    for (int t = 0; t < 3; ++t) {
        StereoPair mono{picture(101, 57, t, 0), {}};
        auto frame = encoder.encode(mono, true, false);
        ASSERT_TRUE(frame) << frame.error().message;
        auto decoded = decoder.decode(frame->bytes, frame->keyframe, 101, 57, true);
        ASSERT_TRUE(decoded) << decoded.error().message;
        EXPECT_EQ(decoded->left.width, 101);
        EXPECT_EQ(decoded->left.pixels, decoded->right.pixels);
        EXPECT_LE(meanError(decoded->left, mono.left), 4.0);
    }
}

TEST(VideoCodecTest, TheDecoderWaitsForAKeyframeAfterAnError) {
    VideoEncoder encoder;
    std::vector<VideoFrame> frames;
    for (int t = 0; t < 4; ++t) {
        auto frame = encoder.encode(pairAt(128, 64, t), false, t == 3);
        ASSERT_TRUE(frame);
        frames.push_back(std::move(*frame));
    }
    VideoDecoder late;  // joined after the keyframe
    EXPECT_FALSE(late.decode(frames[1].bytes, false, 128, 64, false));
    EXPECT_FALSE(late.synced());
    VideoDecoder broken;
    ASSERT_TRUE(broken.decode(frames[0].bytes, true, 128, 64, false));
    std::vector<uint8_t> truncated(
        frames[1].bytes.begin(),
        frames[1].bytes.begin() + static_cast<std::ptrdiff_t>(frames[1].bytes.size() / 3));
    // A truncated frame, or one of the wrong size, is an error, and the P-frame after it is refused.
    const bool truncatedOk = broken.decode(truncated, false, 128, 64, false).hasValue();
    const bool wrongSizeOk = broken.decode(frames[2].bytes, false, 64, 64, false).hasValue();
    EXPECT_FALSE(truncatedOk && wrongSizeOk);
    EXPECT_FALSE(broken.decode(frames[2].bytes, false, 128, 64, false));
    // The next keyframe starts it again.
    EXPECT_TRUE(frames[3].keyframe);
    auto again = broken.decode(frames[3].bytes, true, 128, 64, false);
    EXPECT_TRUE(again) << again.error().message;
    EXPECT_TRUE(late.decode(frames[3].bytes, true, 128, 64, false));
}

TEST(VideoCodecTest, SixteenBitPairsAreRefused) {
    VideoEncoder encoder;
    StereoPair deep = pairAt(64, 64, 0);
    deep.left.bits = 16;
    deep.right.bits = 16;
    auto frame = encoder.encode(deep, false, false);
    ASSERT_FALSE(frame);
    EXPECT_EQ(frame.error().code, proto::ErrorCode::Unsupported);
}

TEST(VideoCodecTest, ABitrateChangeKeepsTheStreamWithoutAKeyframe) {
    VideoEncoder encoder;
    VideoDecoder decoder;
    for (int t = 0; t < 10; ++t) {
        encoder.setBitrateKbps(t < 5 ? 2000 : 300);
        auto frame = encoder.encode(pairAt(256, 128, t), false, false);
        ASSERT_TRUE(frame);
        EXPECT_EQ(frame->keyframe, t == 0);
        EXPECT_TRUE(decoder.decode(frame->bytes, frame->keyframe, 256, 128, false)) << "frame " << t;
    }
    EXPECT_EQ(encoder.bitrateKbps(), 300);
}

// realTime plans each frame for the pace given: a frame every 100 ms may take three times the bits of
// one every 33 ms at the same bitrate (the same frames; x264 with one thread is deterministic).
TEST(VideoCodecTest, AGivenPacePlansTheFramesBitsWhateverTheyCameAt) {
    auto streamBytes = [](double paceMs) {
        VideoOptions options;
        options.realTime = true;
        options.bitrateKbps = 400;
        VideoEncoder encoder(options);
        encoder.setPaceMs(paceMs);
        std::size_t bytes = 0;
        for (int t = 0; t < 20; ++t) {
            auto frame = encoder.encode(pairAt(256, 128, t), false, false);
            EXPECT_TRUE(frame);
            bytes += frame && t > 0 ? frame->bytes.size() : 0;  // the IDR aside
        }
        return static_cast<double>(bytes);
    };
    const double atReaderPace = streamBytes(1000.0 / 30);
    const double atThirdOfIt = streamBytes(100);
    EXPECT_GT(atThirdOfIt, 1.5 * atReaderPace) << atReaderPace << " against " << atThirdOfIt;
}

TEST(VideoCodecTest, AVp9StreamDecodesWithinThreeCountsAndStartsWithAKeyframe) {
    Vp9Options options;
    options.bitrateKbps = 2000;
    Vp9Encoder encoder(options);
    VideoDecoder decoder(VideoCodec::Vp9);
    std::vector<VideoFrame> frames;
    for (int t = 0; t < 12; ++t) {
        const StereoPair source = pairAt(256, 128, t);
        auto frame = encoder.encode(source, false, false);
        ASSERT_TRUE(frame) << frame.error().message;
        // A keyframe at the start, none after it.
        EXPECT_EQ(frame->keyframe, t == 0) << "frame " << t;
        ASSERT_FALSE(frame->bytes.empty());
        auto decoded = decoder.decode(frame->bytes, frame->keyframe, 256, 128, false);
        ASSERT_TRUE(decoded) << "frame " << t << ": " << decoded.error().message;
        ASSERT_EQ(decoded->left.width, 256);
        ASSERT_EQ(decoded->right.height, 128);
        EXPECT_LE(meanError(decoded->left, source.left), 3.0) << "frame " << t;
        EXPECT_LE(meanError(decoded->right, source.right), 3.0) << "frame " << t;
        frames.push_back(std::move(*frame));
    }
    // Odd sizes and mono are cropped back; a decoder that joins late waits for a keyframe.
    Vp9Encoder odd;
    VideoDecoder oddDecoder(VideoCodec::Vp9);
    auto frame = odd.encode(StereoPair{picture(101, 57, 0, 0), {}}, true, false);
    ASSERT_TRUE(frame) << frame.error().message;
    auto decoded = oddDecoder.decode(frame->bytes, frame->keyframe, 101, 57, true);
    ASSERT_TRUE(decoded) << decoded.error().message;
    EXPECT_LE(meanError(decoded->left, picture(101, 57, 0, 0)), 4.0);
    VideoDecoder late(VideoCodec::Vp9);
    auto refused = late.decode(frames[3].bytes, false, 256, 128, false);
    ASSERT_FALSE(refused);
    EXPECT_NE(refused.error().message.find("vp9"), std::string::npos) << refused.error().message;
}

}  // namespace
}  // namespace slabcast::payload
