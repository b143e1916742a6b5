#pragma once
// JPEG-LS (ISO/IEC 14495-1) through CharLS, lossless, for one eye's grey image: the protocol's
// jpeg_ls encoding (messages.json), which ImageEncoder and ImageDecoder call, and which
// `slabcast-bench encode` measures beside the other lossless encodings (EncodeBench.md). Stateless;
// any thread.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::payload {

// One greyscale component of image.bits bits a sample, NEAR = 0 (lossless), no SPIFF header.
proto::Result<std::vector<uint8_t>> encodeJpegLs(const GreyImage& image);
// The image back; fails on a stream that is not one grey component of 8 or 16 bits, and (before it
// allocates or decodes anything) on one whose frame is not expected's size and depth where that is
// given (ImageDecoder gives the frame header's).
struct JpegLsShape {
    int width = 0, height = 0, bits = 0;
};
proto::Result<GreyImage> decodeJpegLs(std::span<const uint8_t> bytes,
                                      std::optional<JpegLsShape> expected = std::nullopt);

}  // namespace slabcast::payload
