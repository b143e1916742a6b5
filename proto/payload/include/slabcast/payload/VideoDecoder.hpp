#pragma once
// Decodes the H.264 stream of one connection (messages.json encoding "h264", payload/VideoEncoder.hpp)
// back into stereo pairs through libavcodec: one side-by-side frame a pair, cropped to the header's
// size and split into the eyes. Low delay (one thread, AV_CODEC_FLAG_LOW_DELAY): a frame in, its
// picture out. Frames must come in the order sent; decoding starts at a keyframe. An error (a P-frame
// with no keyframe before it, a corrupt or concealed picture) leaves the decoder waiting for the next
// keyframe: the client asks for one (`{"type":"keyframe"}`).
//
// Owns its libavcodec context; not thread-safe. One per connection.

#include <cstdint>
#include <memory>
#include <span>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::payload {

class VideoDecoder {
  public:
    VideoDecoder();
    ~VideoDecoder();
    VideoDecoder(const VideoDecoder&) = delete;
    VideoDecoder& operator=(const VideoDecoder&) = delete;

    // width and height of each eye as the frame header gives them; mono: one eye in the frame.
    proto::Result<StereoPair> decode(std::span<const uint8_t> accessUnit, bool keyframe, int width,
                                     int height, bool mono);
    // True from a keyframe until an error.
    bool synced() const { return mSynced; }
    uint64_t frames() const { return mFrames; }

  private:
    struct AvCodec;
    std::unique_ptr<AvCodec> mAv;
    bool mSynced = false;
    uint64_t mFrames = 0;
};

}  // namespace slabcast::payload
