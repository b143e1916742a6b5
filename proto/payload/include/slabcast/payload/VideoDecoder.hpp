#pragma once
// Decodes the H.264 stream of one connection (messages.json encoding "h264", payload/VideoEncoder.hpp)
// back into stereo pairs through libavcodec (or, for slabcast-bench video's VP9 rows, a VP9 stream of
// the same layout, payload/Vp9Encoder.hpp, through libavcodec's native vp9 decoder): one side-by-side
// frame a pair, cropped to the header's size and split into the eyes. Low delay (one thread,
// AV_CODEC_FLAG_LOW_DELAY): a frame in, its picture out. Frames must come in the order sent; decoding
// starts at a keyframe. An error (a P-frame with no keyframe before it, a corrupt or concealed
// picture) leaves the decoder waiting for the next keyframe: the client asks for one
// (`{"type":"keyframe"}`).
//
// Owns its libavcodec context; not thread-safe. One per connection.

#include <cstdint>
#include <memory>
#include <span>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::payload {

// The stream's codec. Only H264 is a protocol encoding; Vp9 is measured beside it (EncodeBench.md).
enum class VideoCodec { H264, Vp9 };

// "h264", "vp9": the name errors and the bench use.
const char* videoCodecName(VideoCodec codec);

class VideoDecoder {
  public:
    explicit VideoDecoder(VideoCodec codec = VideoCodec::H264);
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
    VideoCodec mCodec;
    std::unique_ptr<AvCodec> mAv;
    bool mSynced = false;
    uint64_t mFrames = 0;
};

}  // namespace slabcast::payload
