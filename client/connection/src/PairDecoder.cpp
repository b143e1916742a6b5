#include "slabcast/connection/PairDecoder.hpp"

#include <string>

#include "slabcast/payload/ImageDecoder.hpp"

namespace slabcast::connection {

proto::Result<ReceivedPair> decodePair(std::span<const uint8_t> message) {
    auto frame = proto::decodeFrame(message);
    if (!frame) {
        return frame.error();
    }
    const proto::FrameHeader& h = frame->header;
    ReceivedPair pair;
    pair.header = h;
    for (int eye = 0; eye < 2; ++eye) {
        auto image =
            payload::ImageDecoder::decode(eye == 0 ? frame->left : frame->right, h.encoding,
                                          static_cast<int>(h.width), static_cast<int>(h.height), h.bits);
        if (!image) {
            return proto::makeError(image.error().code, std::string(eye == 0 ? "left" : "right") +
                                                            " eye: " + image.error().message);
        }
        (eye == 0 ? pair.images.left : pair.images.right) = std::move(image.value());
    }
    return pair;
}

}  // namespace slabcast::connection
