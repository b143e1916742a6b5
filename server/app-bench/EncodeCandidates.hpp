#pragma once
// The encodings `slabcast-bench encode` measures on a rendered eye (EncodeBench.md): the protocol's
// own, as the server runs them (ImageEncoder, decoded by ImageDecoder), plus lossless candidates for
// the final pair that the protocol does not carry: zstd at other levels (with and without the row
// delta; their payloads are still the protocol's zstd and zstd_delta, since the level is the
// encoder's alone) and JPEG-LS (CharLS). Each holds its own compression state: one thread.

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::bench {

struct EncodeCandidate {
    std::string encoding;  // the protocol's name, or "jpeg_ls" for the bench-only one
    int level = 0;         // zstd's level or JPEG's quality; 0 where neither applies
    bool lossless = true;  // the bench checks that its decode gives back every pixel
    std::function<proto::Result<std::vector<uint8_t>>(const payload::GreyImage&)> encode;
    // `like` gives the size and depth the frame header would carry.
    std::function<proto::Result<payload::GreyImage>(std::span<const uint8_t>, const payload::GreyImage& like)>
        decode;
};

// raw, zstd and zstd_delta at each of zstdLevels (zstd's level 1 is the protocol's encoder itself),
// the server's zstd_delta (its level, ImageEncoder::ZSTD_DELTA_LEVEL, with a faster match search),
// PNG (OIIO, zlib level 1 as the server writes it), JPEG-LS, and JPEG at each quality.
std::vector<EncodeCandidate> encodeCandidates(const std::vector<int>& zstdLevels,
                                              const std::vector<int>& jpegQualities);

}  // namespace slabcast::bench
