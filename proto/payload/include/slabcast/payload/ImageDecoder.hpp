#pragma once
// Decodes a pair payload back into a GreyImage: what a client does. Used by the tests and by
// slabcast-load to check the content of what it receives. Stateless; any thread.

#include <cstdint>
#include <span>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::payload {

class ImageDecoder {
  public:
    // width, height and bits as the frame header gives them; the payload must decode to exactly that.
    static proto::Result<GreyImage> decode(std::span<const uint8_t> payload, proto::Encoding encoding,
                                           int width, int height, int bits);
};

}  // namespace slabcast::payload
