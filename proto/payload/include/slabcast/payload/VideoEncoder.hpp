#pragma once
// One H.264 stream of stereo pairs through libx264 (messages.json encoding "h264"): each pair becomes
// one side-by-side frame (left eye left, 2W x H; a mono pair W x H), one Annex B access unit, in a
// low-latency configuration: no B-frames, no lookahead, tune zerolatency, few threads, VBV-bounded
// bitrate, SPS/PPS with every IDR. The first frame, the first of a new size and any frame asked for
// with `keyframe` is an IDR; every other frame is a P-frame that needs all frames before it since the
// last IDR, so the caller must deliver every frame it encodes, in order (session/SessionVideo.hpp).
//
// 8 bits only: the display values go in as luma (full range, flagged in the VUI) with flat chroma.
// Odd sizes are padded to even by repeating the last column and row; the decoder crops.
//
// Owns its x264 encoder; not thread-safe (one stream, one caller at a time).

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::payload {

struct VideoOptions {
    std::string preset = "superfast";  // x264's --preset (the tune is always zerolatency)
    int bitrateKbps = 1500;            // target and VBV maximum rate
    double vbvFrames = 2;              // the VBV buffer in frames at fps: how much one frame may exceed
    int fps = 30;                      // the frame rate rate control plans for
    int threads = 1;                   // x264 threads (sliced threads when more than one)
    bool reconstruct = false;          // also return the decoded picture (what a client will see)
    bool measureLoss = false;          // also measure the frame's loss (VideoFrame::lossCounts)
    // Frames come at the pace the reader and the renderer allow, often below fps: x264 plans
    // bitrateKbps / fps a frame, so the rate asked of it is scaled by fps over the frame rate (at
    // most 4x) to spend bitrateKbps a second of real time: the rate setPaceMs gives, else the rate
    // the frames are measured to come at. false: frames at fps (a bench).
    bool realTime = false;
};

struct VideoFrame {
    std::vector<uint8_t> bytes;       // one access unit, Annex B
    bool keyframe = false;            // an IDR: a decoder may start here
    std::optional<StereoPair> shown;  // with VideoOptions::reconstruct: the frame as decoded
    // With VideoOptions::measureLoss: the mean absolute difference, in counts, between the frame as
    // decoded and as given (its padding aside): what the codec lost in this frame.
    double lossCounts = 0;
};

class VideoEncoder {
  public:
    explicit VideoEncoder(VideoOptions options = {});
    ~VideoEncoder();
    VideoEncoder(const VideoEncoder&) = delete;
    VideoEncoder& operator=(const VideoEncoder&) = delete;

    // Encodes the pair (8-bit images of one size; `mono`: the left image only). A new frame size opens
    // a new x264 encoder, whose first frame is an IDR; `keyframe` forces one.
    proto::Result<VideoFrame> encode(const StereoPair& pair, bool mono, bool keyframe);
    // Takes effect at the next frame (x264_encoder_reconfig: the VBV rates; no IDR) when it moves the
    // rate by more than 5 %.
    void setBitrateKbps(int kbps);
    // realTime: plan for a frame every `ms` from the next frame on (0: the frames' measured interval).
    // A server gives the pace its reader asks for: the measured one would include the link's own
    // gaps, which bigger frames widen (LinkTest: 2 Mbit/s, 24 instead of 30 frames a second).
    void setPaceMs(double ms);
    int bitrateKbps() const { return mOptions.bitrateKbps; }
    uint64_t frames() const { return mFrames; }

  private:
    struct X264;
    proto::Result<void> open(int width, int height);
    // The rate asked of x264: bitrateKbps, scaled to the measured pace (VideoOptions::realTime).
    int paceKbps() const;
    void observePace();
    static constexpr double MAX_PACE_SCALE = 4;

    VideoOptions mOptions;
    std::unique_ptr<X264> mX264;
    int mWidth = 0;  // the frame's size as padded
    int mHeight = 0;
    uint64_t mFrames = 0;
    int mAppliedKbps = 0;    // the rate x264 was last given
    double mIntervalMs = 0;  // the frames' mean interval (realTime), 0 before a second frame
    double mPaceMs = 0;      // the interval setPaceMs gave (0: none)
    std::chrono::steady_clock::time_point mLastFrameAt{};
};

}  // namespace slabcast::payload
