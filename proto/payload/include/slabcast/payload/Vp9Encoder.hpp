#pragma once
// A VP9 stream of stereo pairs through libvpx, measured beside the h264 stream (slabcast-bench video
// --codecs h264,vp9; EncodeBench.md "VP9 beside H.264"). Not a protocol encoding: the server does not
// link it. The same picture as VideoEncoder's: one side-by-side frame a pair (2W x H; mono W x H),
// 8-bit display values as full-range luma, flat chroma, odd sizes padded to even. Realtime settings:
// VPX_DL_REALTIME, one pass, CBR, no lag, no error resilience, one thread; a keyframe only at the
// start, at a new size or when asked for. Every frame depends on the ones before it since the last
// keyframe, so the caller must deliver every frame, in order. payload::VideoDecoder(VideoCodec::Vp9)
// decodes it.
//
// Owns its libvpx encoder; not thread-safe (one stream, one caller at a time).

#include <memory>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/payload/VideoEncoder.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::payload {

struct Vp9Options {
    int bitrateKbps = 1500;   // CBR target
    int cpuUsed = 8;          // libvpx speed, 5..9 in realtime: higher is faster and coarser
    int aqMode = 3;           // VP9E_SET_AQ_MODE: 0 off, 1 variance, 2 complexity, 3 cyclic refresh
    double bufferFrames = 2;  // the rate buffer (rc_buf_sz) in frames at fps, like x264's VBV
    int fps = 30;             // the frame rate rate control plans for (frames come at it: a bench)
};

class Vp9Encoder {
  public:
    explicit Vp9Encoder(Vp9Options options = {});
    ~Vp9Encoder();
    Vp9Encoder(const Vp9Encoder&) = delete;
    Vp9Encoder& operator=(const Vp9Encoder&) = delete;

    // Encodes the pair (8-bit images of one size; `mono`: the left image only) into one VP9 frame
    // (VideoFrame::bytes; shown and lossCounts are left empty). A new frame size opens a new encoder,
    // whose first frame is a keyframe; `keyframe` forces one.
    proto::Result<VideoFrame> encode(const StereoPair& pair, bool mono, bool keyframe);
    uint64_t frames() const { return mFrames; }

  private:
    struct Vpx;
    proto::Result<void> open(int width, int height);

    Vp9Options mOptions;
    std::unique_ptr<Vpx> mVpx;
    int mWidth = 0;  // the frame's size as padded
    int mHeight = 0;
    uint64_t mFrames = 0;
};

}  // namespace slabcast::payload
