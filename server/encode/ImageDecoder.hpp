#pragma once
// Decodes a pair payload back into a GreyImage: what a client does. Used by the tests and by
// slabcast-load to check the content of what it receives. Stateless; any thread.

#include <cstdint>
#include <span>

#include "render/StereoPair.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::encode {

class ImageDecoder {
  public:
    // width, height and bits as the frame header gives them; the payload must decode to exactly that.
    static proto::Result<render::GreyImage> decode(std::span<const uint8_t> payload, proto::Encoding encoding,
                                                   int width, int height, int bits);
};

}  // namespace slabcast::encode
