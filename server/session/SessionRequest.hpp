#pragma once
// What passes between the net layer and the render side: a session's request, and the pairs (or the
// error) it gets back. Plain data, so that server/net needs none of RenderService's machinery.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "session/StreamSettings.hpp"
#include "slabcast/proto/FrameHeader.hpp"
#include "slabcast/proto/Result.hpp"
#include "slabcast/proto/View.hpp"

namespace slabcast::session {

// One encoded pair, immutable once made, shared by every session sent it. The header's frame id and
// seq are per session and filled in when it is sent.
struct EncodedPair {
    proto::FrameHeader header;
    std::vector<uint8_t> left;
    std::vector<uint8_t> right;
};

struct OutgoingPair {
    std::shared_ptr<const EncodedPair> pair;
    uint32_t seq = 0;
    // The header's error_centicounts for this delivery: the error of its step as known now (a pair
    // from the cache was encoded before its step was measured on the volume).
    uint16_t errorCentiCounts = 0;
};

struct SessionRequest {
    int volumeIndex = -1;  // into the Catalog; -1: nothing open, nothing to render
    proto::View view;
    uint32_t seq = 0;  // of the last view command applied
    StreamSettings settings;
};

// What the render side has made for a session since it last took: a pair, or a render or encode
// failure for its request.
struct SessionDelivery {
    std::optional<OutgoingPair> pair;
    std::optional<proto::Error> error;
    bool more = false;  // another pair waited behind this one (an h264 frame's): take again
};

}  // namespace slabcast::session
