#pragma once
// One session's H.264 stream of interactive pairs (messages.json encoding "h264"): its x264 encoder
// (payload/VideoEncoder.hpp), the client's keyframe requests, and the bitrate its link allows.
//
// The stream's frames depend on each other, so no frame the encoder made may be lost: SessionSlots
// never replaces a frame in the outbox (what is delivered after it waits behind it), and the one
// encoder thread of the session's worker encodes its frames in the order they were rendered. Should
// one be lost all the same (a render error replaces it), droppedFrame() makes the next frame an IDR.
//
// Made by SessionSlots (under the RenderService's mutex) the first time a session's interactive pair
// is h264, and shared with the jobs that encode for it: it lives as long as the session or the last
// encode in flight. Its own mutex: requestKeyframe and droppedFrame come from the service and
// encoder threads under the service's mutex, encode from an encoder thread without it.

#include <chrono>
#include <mutex>

#include "slabcast/payload/VideoEncoder.hpp"

namespace slabcast::session {

class SessionVideo {
  public:
    using Clock = std::chrono::steady_clock;

    // At most one IDR a request interval (messages.json client keyframe.keyframe_interval_ms): a
    // client spamming requests gets one keyframe each interval, not one a frame.
    static std::chrono::milliseconds keyframeInterval();
    // The rate asked of x264 when the link is not measured: 30 pairs/s of a 1024 x 512 drag at
    // superfast measured about 45 dB at 1 Mbit/s and 47 dB at 1.4 (issue 24, slabcast-bench encode).
    static constexpr int DEFAULT_KBPS = 1500;
    // The share of the measured link asked of x264: its ABR spends about 0.85 of what it is asked
    // (slabcast-bench video), so the stream takes about 0.7 of the link, and the rest is left for the
    // replies and the estimate's error (a final pair waits for the link to drain anyway).
    static constexpr double LINK_SHARE = 0.85;
    static constexpr int MIN_KBPS = 150;
    static constexpr int MAX_KBPS = 8000;
    // The bitrate for a link of this many bytes a second (0: not measured).
    static int bitrateKbps(double linkBytesPerSecond);

    SessionVideo();

    // The client asked for a keyframe: the next frame (at most one per keyframeInterval) is an IDR.
    void requestKeyframe();
    // A frame of the stream was lost before it was sent: the next frame is an IDR.
    void droppedFrame();
    // The pair as the next frame of the stream, at kbps for a frame every paceMs (0: as measured;
    // VideoEncoder::setPaceMs), at width x height an eye: a smaller pair (an interactive step at
    // 1/scale) is upscaled bilinearly first, as a client would show it, so that the ladder's steps
    // do not change the stream's size (each new size costs an IDR).
    proto::Result<payload::VideoFrame> encode(const payload::StereoPair& pair, bool mono, int kbps,
                                              double paceMs, int width, int height);

    uint64_t keyframes() const;

  private:
    mutable std::mutex mMutex;
    payload::VideoEncoder mEncoder;
    bool mRequested = false;  // a client's request not yet served
    bool mDropped = false;    // a lost frame: an IDR at once, whatever the interval
    Clock::time_point mLastKeyframe{};
    uint64_t mKeyframes = 0;
};

}  // namespace slabcast::session
