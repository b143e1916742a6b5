// The pair-frame decoder a client runs on every binary message: the header (proto/FrameHeader) and
// then each eye's payload (payload::ImageDecoder) at the size the header claims.
#include <cstddef>
#include <cstdint>
#include <span>

#include "slabcast/payload/ImageDecoder.hpp"
#include "slabcast/proto/FrameHeader.hpp"

namespace {
// A header may claim any size; a client refuses anything larger than the protocol's image limit
// before decoding, so the fuzzer does too (and stays within its memory limit).
constexpr uint64_t MAX_PIXELS = 4096ULL * 4096ULL;
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    using namespace slabcast;
    auto frame = proto::decodeFrame(std::span<const uint8_t>(data, size));
    if (!frame) {
        return 0;
    }
    const proto::FrameHeader& h = frame->header;
    if (h.width == 0 || h.height == 0 || h.width > MAX_PIXELS || h.height > MAX_PIXELS ||
        uint64_t{h.width} * h.height > MAX_PIXELS) {
        return 0;
    }
    const auto encoding = proto::encodingFromId(static_cast<int>(h.encoding));
    if (!encoding) {
        return 0;
    }
    for (const auto& eye : {frame->left, frame->right}) {
        (void)payload::ImageDecoder::decode(eye, *encoding, static_cast<int>(h.width),
                                            static_cast<int>(h.height), static_cast<int>(h.bits));
    }
    return 0;
}
