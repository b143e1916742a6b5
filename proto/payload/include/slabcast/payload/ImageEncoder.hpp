#pragma once
// Turns one eye's GreyImage into a payload of one of the protocol's encodings (messages.json
// "encodings"): raw, zstd, zstd with a row-delta filter, PNG or JPEG. Holds its compression contexts,
// so make one per thread and reuse it (no per-frame setup); not thread-safe.

#include <cstdint>
#include <memory>
#include <vector>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::payload {

struct EncodedImage {
    std::vector<uint8_t> bytes;
    int bits = 8;  // bits a pixel once decoded: JPEG is always 8
};

class ImageEncoder {
  public:
    // zstd_delta's zstd level; its other parameters are ImageEncoder.cpp's (setDeltaParameters).
    static constexpr int ZSTD_DELTA_LEVEL = -2;

    ImageEncoder();
    ~ImageEncoder();
    ImageEncoder(const ImageEncoder&) = delete;
    ImageEncoder& operator=(const ImageEncoder&) = delete;

    // jpegQuality in [1, 100]; zstd runs at level 1, zstd_delta with a faster match search that keeps
    // its size (ImageEncoder.cpp's setDeltaParameters).
    proto::Result<EncodedImage> encode(const GreyImage& image, proto::Encoding encoding, int jpegQuality);

    // The raw payload (rows from the top; 16 bits little-endian), which every other encoding starts from.
    static void rawBytes(const GreyImage& image, std::vector<uint8_t>& out);
    // Each value minus its left neighbour modulo 2^bits, in the raw layout; undone by ImageDecoder.
    static void rowDelta(const GreyImage& image, std::vector<uint8_t>& out);

  private:
    struct Contexts;
    std::unique_ptr<Contexts> mContexts;
    std::vector<uint8_t> mScratch;
};

}  // namespace slabcast::payload
