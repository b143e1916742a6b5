#pragma once
// One connection's pair decoder: what decodePair does for the stateless encodings, and the h264
// stream (messages.json "encodings") through one payload::VideoDecoder, whose frames must come in
// the order received. After an h264 frame that does not decode (a P-frame with no keyframe before
// it, a corrupt picture), keyframeRequest() gives the {"type":"keyframe"} message to send, at most
// one a keyframe_interval_ms, until a keyframe decodes.
//
// Thread: the caller's, one at a time. Make a new one (or reset()) for each new connection: a new
// session's stream starts at its own keyframe.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "slabcast/connection/PairDecoder.hpp"
#include "slabcast/payload/VideoDecoder.hpp"

namespace slabcast::connection {

class StreamDecoder {
  public:
    using Clock = std::chrono::steady_clock;

    StreamDecoder();
    ~StreamDecoder();

    // As decodePair; an h264 frame goes through the stream's decoder.
    proto::Result<ReceivedPair> decode(std::span<const uint8_t> message);
    // The keyframe request to send now, if the stream needs one and none was sent within the interval.
    std::optional<std::string> keyframeRequest(Clock::time_point now);
    void reset();

    uint64_t videoFrames() const { return mVideo ? mVideo->frames() : 0; }
    uint64_t videoErrors() const { return mVideoErrors; }

  private:
    std::unique_ptr<payload::VideoDecoder> mVideo;  // made at the first h264 frame
    bool mNeedKeyframe = false;
    std::optional<Clock::time_point> mLastRequest;
    uint64_t mVideoErrors = 0;
};

}  // namespace slabcast::connection
