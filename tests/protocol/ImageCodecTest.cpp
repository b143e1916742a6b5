// Every pair encoding round-trips through ImageDecoder (JPEG within a tolerance), for 8 and 16 bits.

#include <random>

#include <gtest/gtest.h>

#include "slabcast/payload/ImageDecoder.hpp"
#include "slabcast/payload/ImageEncoder.hpp"

namespace slabcast::payload {
namespace {

payload::GreyImage testImage(int w, int h, int bits) {
    payload::GreyImage image{w, h, bits, std::vector<uint16_t>(static_cast<std::size_t>(w) * h)};
    std::mt19937 rng(7);
    const int maxValue = bits == 16 ? 65535 : 255;
    for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
            // A smooth ramp with noise and one hard edge: what projections look like.
            const double x = (u + v) / static_cast<double>(w + h);
            int value = static_cast<int>(x * maxValue * 0.8) + static_cast<int>(rng() % 8) * (maxValue / 255);
            if (u > w / 2) {
                value = maxValue - value / 2;
            }
            image.pixels[static_cast<std::size_t>(v) * w + u] =
                static_cast<uint16_t>(std::clamp(value, 0, maxValue));
        }
    }
    return image;
}

TEST(ImageCodec, LosslessEncodingsRoundTrip) {
    ImageEncoder encoder;
    for (int bits : {8, 16}) {
        const auto image = testImage(37, 21, bits);
        for (auto e : {proto::Encoding::Raw, proto::Encoding::Zstd, proto::Encoding::ZstdDelta,
                       proto::Encoding::Png, proto::Encoding::JpegLs}) {
            SCOPED_TRACE(std::string(proto::encodingName(e)) + " " + std::to_string(bits));
            auto encoded = encoder.encode(image, e, 85);
            ASSERT_TRUE(encoded.hasValue()) << encoded.error().message;
            EXPECT_EQ(encoded->bits, bits);
            auto decoded = ImageDecoder::decode(encoded->bytes, e, image.width, image.height, bits);
            ASSERT_TRUE(decoded.hasValue()) << decoded.error().message;
            EXPECT_EQ(decoded->pixels, image.pixels);
        }
    }
}

// The row delta (vectorized in ImageEncoder.cpp) against its definition, at widths around the vector
// lengths and at both depths; and zstd_delta round-trips a pair-sized image (several zstd blocks
// and more than its 128 KiB window).
TEST(ImageCodec, RowDeltaIsEachValueLessItsLeftNeighbour) {
    for (int bits : {8, 16}) {
        for (int w : {1, 2, 15, 16, 17, 33, 64, 513}) {
            SCOPED_TRACE(std::to_string(bits) + " bits, width " + std::to_string(w));
            const auto image = testImage(w, 5, bits);
            std::vector<uint8_t> got;
            ImageEncoder::rowDelta(image, got);
            std::vector<uint8_t> want;
            for (int v = 0; v < image.height; ++v) {
                uint16_t left = 0;
                for (int u = 0; u < w; ++u) {
                    const uint16_t value = image.pixels[static_cast<std::size_t>(v) * w + u];
                    const auto d = static_cast<uint16_t>(value - left);
                    left = value;
                    want.push_back(static_cast<uint8_t>(d));
                    if (bits == 16) {
                        want.push_back(static_cast<uint8_t>(d >> 8));
                    }
                }
            }
            EXPECT_EQ(got, want);
        }
        ImageEncoder encoder;
        const auto large = testImage(512, 512, bits);
        auto encoded = encoder.encode(large, proto::Encoding::ZstdDelta, 0);
        ASSERT_TRUE(encoded.hasValue()) << encoded.error().message;
        auto decoded =
            ImageDecoder::decode(encoded->bytes, proto::Encoding::ZstdDelta, large.width, large.height, bits);
        ASSERT_TRUE(decoded.hasValue()) << decoded.error().message;
        EXPECT_EQ(decoded->pixels, large.pixels);
    }
}

TEST(ImageCodec, RawLayoutIsLittleEndianRowsFromTheTop) {
    payload::GreyImage image{2, 1, 16, {0x0102, 0xa0b0}};
    std::vector<uint8_t> raw;
    ImageEncoder::rawBytes(image, raw);
    EXPECT_EQ(raw, (std::vector<uint8_t>{0x02, 0x01, 0xb0, 0xa0}));
    ImageEncoder::rowDelta(image, raw);
    const uint16_t delta = static_cast<uint16_t>(0xa0b0 - 0x0102);
    EXPECT_EQ(raw, (std::vector<uint8_t>{0x02, 0x01, static_cast<uint8_t>(delta),
                                         static_cast<uint8_t>(delta >> 8)}));
}

TEST(ImageCodec, JpegIsCloseAndEightBits) {
    ImageEncoder encoder;
    for (int bits : {8, 16}) {
        const auto image = testImage(64, 48, bits);
        auto encoded = encoder.encode(image, proto::Encoding::Jpeg, 90);
        ASSERT_TRUE(encoded.hasValue()) << encoded.error().message;
        EXPECT_EQ(encoded->bits, 8);
        auto decoded = ImageDecoder::decode(encoded->bytes, proto::Encoding::Jpeg, 64, 48, 8);
        ASSERT_TRUE(decoded.hasValue()) << decoded.error().message;
        double error = 0;
        for (std::size_t i = 0; i < image.pixels.size(); ++i) {
            const double want = bits == 16 ? image.pixels[i] / 257.0 : image.pixels[i];
            error += std::abs(want - decoded->pixels[i]);
        }
        EXPECT_LT(error / static_cast<double>(image.pixels.size()), 4.0);
    }
}

// The stream cut after its header: its scan is missing.
std::vector<uint8_t> junkOf(std::vector<uint8_t> bytes) {
    bytes.resize(std::min<std::size_t>(bytes.size(), 40));
    return bytes;
}

TEST(ImageCodec, DecoderRefusesWhatDoesNotFit) {
    const std::vector<uint8_t> junk = {1, 2, 3};
    for (auto e : {proto::Encoding::Raw, proto::Encoding::Zstd, proto::Encoding::ZstdDelta,
                   proto::Encoding::Png, proto::Encoding::Jpeg, proto::Encoding::JpegLs}) {
        EXPECT_FALSE(ImageDecoder::decode(junk, e, 4, 4, 8).hasValue()) << proto::encodingName(e);
    }
    ImageEncoder encoder;
    auto png = encoder.encode(testImage(8, 8, 8), proto::Encoding::Png, 0);
    ASSERT_TRUE(png.hasValue());
    EXPECT_FALSE(ImageDecoder::decode(png->bytes, proto::Encoding::Png, 9, 8, 8).hasValue());
}

// A jpeg_ls payload must be the frame header's size and depth: checked from its own header before
// anything is decoded (a 4-pixel frame header cannot make the decoder fill megabytes).
TEST(ImageCodec, JpegLsMustBeTheHeadersSizeAndDepth) {
    ImageEncoder encoder;
    auto ls = encoder.encode(testImage(8, 6, 16), proto::Encoding::JpegLs, 0);
    ASSERT_TRUE(ls.hasValue()) << ls.error().message;
    EXPECT_TRUE(ImageDecoder::decode(ls->bytes, proto::Encoding::JpegLs, 8, 6, 16).hasValue());
    EXPECT_FALSE(ImageDecoder::decode(ls->bytes, proto::Encoding::JpegLs, 6, 8, 16).hasValue());
    EXPECT_FALSE(ImageDecoder::decode(ls->bytes, proto::Encoding::JpegLs, 8, 6, 8).hasValue());
    EXPECT_FALSE(ImageDecoder::decode(junkOf(ls->bytes), proto::Encoding::JpegLs, 8, 6, 16).hasValue());
}

}  // namespace
}  // namespace slabcast::payload
