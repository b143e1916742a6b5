#include "SideBySideLuma.hpp"

#include <algorithm>
#include <cstddef>
#include <string>

namespace slabcast::payload::detail {

proto::Result<PictureSize> sideBySidePicture(const StereoPair& pair, bool mono, const char* codec) {
    if (pair.left.bits != 8 || (!mono && pair.right.bits != 8)) {
        return proto::makeError(proto::ErrorCode::Unsupported,
                                std::string(codec) + " carries 8-bit pairs only");
    }
    if (pair.left.width <= 0 || pair.left.height <= 0 ||
        (!mono && (pair.right.width != pair.left.width || pair.right.height != pair.left.height))) {
        return proto::makeError(proto::ErrorCode::Internal,
                                std::string(codec) + ": the eyes' images differ in size");
    }
    const auto even = [](int n) { return n + (n & 1); };
    return PictureSize{even((mono ? 1 : 2) * pair.left.width), even(pair.left.height)};
}

void fillSideBySideLuma(const StereoPair& pair, bool mono, uint8_t* luma, int stride, int width, int height) {
    const int eyeWidth = pair.left.width;
    const int eyes = mono ? 1 : 2;
    for (int y = 0; y < height; ++y) {
        const int sy = std::min(y, pair.left.height - 1);
        uint8_t* row = luma + static_cast<std::ptrdiff_t>(y) * stride;
        for (int eye = 0; eye < eyes; ++eye) {
            const GreyImage& image = eye == 0 ? pair.left : pair.right;
            const uint16_t* src = image.pixels.data() + static_cast<std::size_t>(sy) * eyeWidth;
            uint8_t* dst = row + eye * eyeWidth;
            for (int x = 0; x < eyeWidth; ++x) {
                dst[x] = static_cast<uint8_t>(src[x]);
            }
        }
        for (int x = eyes * eyeWidth; x < width; ++x) {
            row[x] = row[x - 1];
        }
    }
}

}  // namespace slabcast::payload::detail
