#pragma once
// A received pair frame into its header and both eyes' images: proto::decodeFrame checks the frame,
// payload::ImageDecoder decodes each eye's payload at the size the header gives. Stateless; any
// thread.

#include <cstdint>
#include <span>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/FrameHeader.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::connection {

struct ReceivedPair {
    proto::FrameHeader header;
    payload::StereoPair images;
};

// An error names the frame's field, or the eye ("left eye: ...") whose payload did not decode.
proto::Result<ReceivedPair> decodePair(std::span<const uint8_t> message);

}  // namespace slabcast::connection
