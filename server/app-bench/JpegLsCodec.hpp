#pragma once
// JPEG-LS (ISO/IEC 14495-1) through CharLS, lossless, for one eye's grey image: a candidate that
// `slabcast-bench encode` measures against the protocol's lossless encodings (EncodeBench.md). Not a
// protocol encoding: the measurement kept zstd_delta. Stateless; any thread.

#include <cstdint>
#include <span>
#include <vector>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::bench {

// One greyscale component of image.bits bits a sample, NEAR = 0 (lossless), no SPIFF header.
proto::Result<std::vector<uint8_t>> encodeJpegLs(const payload::GreyImage& image);
// The image back; fails on a stream that is not one grey component of 8 or 16 bits.
proto::Result<payload::GreyImage> decodeJpegLs(std::span<const uint8_t> bytes);

}  // namespace slabcast::bench
