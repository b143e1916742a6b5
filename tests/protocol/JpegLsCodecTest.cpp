// The jpeg_ls payload encoding (CharLS): lossless at both depths the protocol carries,
// including the extremes of each range and noise that defeats prediction, and a stream that is not
// JPEG-LS is an error, not a crash.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "slabcast/payload/JpegLsCodec.hpp"

using namespace slabcast;

namespace {

// A ramp with every value of the range at its ends, plus noise: what a render and its worst case look like.
payload::GreyImage testImage(int width, int height, int bits) {
    payload::GreyImage image;
    image.width = width;
    image.height = height;
    image.bits = bits;
    const uint32_t top = (1u << bits) - 1;
    std::mt19937 random(7);
    image.pixels.resize(static_cast<std::size_t>(width) * height);
    for (int v = 0; v < height; ++v) {
        for (int u = 0; u < width; ++u) {
            uint32_t value = static_cast<uint32_t>(static_cast<uint64_t>(top) * u / (width - 1));
            if (v % 3 == 1) {
                value = random() & top;
            }
            image.pixels[static_cast<std::size_t>(v) * width + u] = static_cast<uint16_t>(value);
        }
    }
    image.pixels.front() = 0;
    image.pixels.back() = static_cast<uint16_t>(top);
    return image;
}

}  // namespace

TEST(JpegLsCodec, RoundTripIsExactAt8And16Bits) {
    for (int bits : {8, 16}) {
        const payload::GreyImage image = testImage(67, 41, bits);  // odd sizes: no row padding assumed
        auto bytes = payload::encodeJpegLs(image);
        ASSERT_TRUE(bytes) << bytes.error().message;
        EXPECT_GT(bytes->size(), 0u);
        auto back = payload::decodeJpegLs(*bytes);
        ASSERT_TRUE(back) << back.error().message;
        EXPECT_EQ(back->width, image.width) << bits;
        EXPECT_EQ(back->height, image.height) << bits;
        EXPECT_EQ(back->bits, bits);
        EXPECT_EQ(back->pixels, image.pixels) << bits << "-bit image not given back exactly";
    }
}

TEST(JpegLsCodec, AFlatImageCompressesFarBelowItsRawSize) {
    payload::GreyImage flat;
    flat.width = flat.height = 64;
    flat.bits = 16;
    flat.pixels.assign(64 * 64, 40000);
    auto bytes = payload::encodeJpegLs(flat);
    ASSERT_TRUE(bytes) << bytes.error().message;
    EXPECT_LT(bytes->size(), flat.pixels.size() * 2 / 20);
    auto back = payload::decodeJpegLs(*bytes);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->pixels, flat.pixels);
}

TEST(JpegLsCodec, NotJpegLsIsAnError) {
    const std::vector<uint8_t> junk{0xFF, 0xD8, 0x00, 0x01, 0x02, 0x03};
    auto back = payload::decodeJpegLs(junk);
    EXPECT_FALSE(back);
    // Cut inside its header.
    auto truncated = payload::encodeJpegLs(testImage(32, 32, 8));
    ASSERT_TRUE(truncated);
    truncated->resize(12);
    EXPECT_FALSE(payload::decodeJpegLs(*truncated)) << "a cut header must not decode";
}

// Cut inside the scan of a noisy image, with or without an EOI put back: refused (CharLS 2.4 takes
// about 5 s to refuse the one without, so decodeJpegLs refuses any stream not ending in EOI unread).
TEST(JpegLsCodec, AStreamCutInsideItsScanIsRefused) {
    payload::GreyImage noisy{128, 128, 8, {}};
    std::mt19937 random(1);
    for (int i = 0; i < 128 * 128; ++i) {
        noisy.pixels.push_back(static_cast<uint16_t>(108 + random() % 40));
    }
    auto bytes = payload::encodeJpegLs(noisy);
    ASSERT_TRUE(bytes) << bytes.error().message;
    for (const bool eoi : {false, true}) {
        std::vector<uint8_t> cut(bytes->begin(),
                                 bytes->begin() + static_cast<std::ptrdiff_t>(bytes->size() / 2));
        if (eoi) {
            cut.insert(cut.end(), {0xFF, 0xD9});
        }
        EXPECT_FALSE(payload::decodeJpegLs(cut, payload::JpegLsShape{128, 128, 8}))
            << "EOI put back: " << eoi;
    }
}

// Noise that JPEG-LS cannot compress (uniform over every 8-bit value) is larger than CharLS's
// estimate of the output: it still encodes, and comes back exactly.
TEST(JpegLsCodec, IncompressibleNoiseStillEncodes) {
    for (int bits : {8, 16}) {
        payload::GreyImage noise{256, 256, bits, {}};
        std::mt19937 random(2);
        for (int i = 0; i < 256 * 256; ++i) {
            noise.pixels.push_back(static_cast<uint16_t>(random() % (bits == 8 ? 256u : 65536u)));
        }
        auto bytes = payload::encodeJpegLs(noise);
        ASSERT_TRUE(bytes) << bits << ": " << bytes.error().message;
        auto back = payload::decodeJpegLs(*bytes);
        ASSERT_TRUE(back) << back.error().message;
        EXPECT_EQ(back->pixels, noise.pixels);
    }
}
