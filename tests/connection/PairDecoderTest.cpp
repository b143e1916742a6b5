// A received pair frame through the payload decoder (client/connection PairDecoder.hpp): both eyes
// come back as they were encoded, and a broken frame or eye is named.

#include <gtest/gtest.h>

#include "slabcast/connection/PairDecoder.hpp"
#include "slabcast/payload/ImageEncoder.hpp"

namespace slabcast::connection {
namespace {

payload::GreyImage ramp(int w, int h, int bits, int offset) {
    payload::GreyImage image{w, h, bits, std::vector<uint16_t>(static_cast<std::size_t>(w) * h)};
    const int maxValue = (1 << bits) - 1;
    for (std::size_t i = 0; i < image.pixels.size(); ++i) {
        image.pixels[i] = static_cast<uint16_t>((static_cast<int>(i) * 37 + offset) % (maxValue + 1));
    }
    return image;
}

std::vector<uint8_t> frameOf(const payload::GreyImage& left, const payload::GreyImage& right,
                             proto::Encoding encoding, uint32_t seq) {
    payload::ImageEncoder encoder;
    auto l = encoder.encode(left, encoding, 90);
    auto r = encoder.encode(right, encoding, 90);
    EXPECT_TRUE(l.hasValue() && r.hasValue());
    proto::FrameHeader h;
    h.seq = seq;
    h.width = static_cast<uint32_t>(left.width);
    h.height = static_cast<uint32_t>(left.height);
    h.bits = static_cast<uint8_t>(l->bits);
    h.encoding = encoding;
    h.flags = proto::FRAME_FINAL;
    return proto::encodeFrame(h, l->bytes, r->bytes);
}

TEST(PairDecoderTest, BothEyesComeBackAsTheyWereEncoded) {
    for (int bits : {8, 16}) {
        for (auto e : {proto::Encoding::Raw, proto::Encoding::ZstdDelta, proto::Encoding::Png}) {
            SCOPED_TRACE(std::string(proto::encodingName(e)) + " " + std::to_string(bits));
            const auto left = ramp(19, 7, bits, 0);
            const auto right = ramp(19, 7, bits, 5);
            auto pair = decodePair(frameOf(left, right, e, 42));
            ASSERT_TRUE(pair.hasValue()) << pair.error().message;
            EXPECT_EQ(pair->header.seq, 42u);
            EXPECT_TRUE(pair->header.isFinal());
            EXPECT_EQ(pair->images.left.width, 19);
            EXPECT_EQ(pair->images.left.height, 7);
            EXPECT_EQ(pair->images.left.pixels, left.pixels);
            EXPECT_EQ(pair->images.right.pixels, right.pixels);
        }
    }
}

TEST(PairDecoderTest, ABrokenFrameOrEyeIsNamed) {
    auto frame = frameOf(ramp(8, 8, 8, 0), ramp(8, 8, 8, 1), proto::Encoding::Png, 1);
    // The right eye's payload is not a PNG (the frame itself adds up).
    auto good = proto::decodeFrame(frame);
    ASSERT_TRUE(good.hasValue());
    const proto::FrameHeader h = good->header;
    const std::vector<uint8_t> left(good->left.begin(), good->left.end());
    const std::vector<uint8_t> right(good->right.size(), 0xab);
    auto broken = decodePair(proto::encodeFrame(h, left, right));
    ASSERT_FALSE(broken.hasValue());
    EXPECT_EQ(broken.error().message.rfind("right eye: ", 0), 0u) << broken.error().message;

    frame.resize(frame.size() - 1);  // the payload sizes no longer add up
    auto shortFrame = decodePair(frame);
    ASSERT_FALSE(shortFrame.hasValue());
    EXPECT_FALSE(shortFrame.error().message.empty());
}

}  // namespace
}  // namespace slabcast::connection
