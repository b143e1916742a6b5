#pragma once
// A rotation drag's pairs through the h264 stream the server sends for interactive pairs
// (payload::VideoEncoder), or a VP9 stream of the same layout measured beside it (payload::Vp9Encoder),
// and back through the decoder a client runs (payload::VideoDecoder): bytes,
// encode and decode ms a pair, and each decoded pair for the caller to measure. Shared by
// slabcast-bench video (VideoBench.cpp) and quality's h264 rows (QualityBench.cpp). Plain functions;
// any thread, one call at a time per set of frames.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/payload/VideoDecoder.hpp"
#include "slabcast/proto/Result.hpp"
#include "slabcast/proto/View.hpp"

namespace slabcast::bench {

struct VideoRow {
    std::string preset = "superfast";  // x264's preset (the server's)
    int kbps = 1000;                   // the stream's target rate at 30 pairs/s (both streams together)
    bool twoStreams = false;           // an eye a stream (mono frames) instead of side by side
    payload::VideoCodec codec = payload::VideoCodec::H264;
    int vp9CpuUsed = 8;  // vp9: libvpx's speed (preset is x264's only)
    int vp9AqMode = 3;   // vp9: VP9E_SET_AQ_MODE
};

struct VideoStreamed {
    double bytes = 0;     // mean over the frames, the first IDR included (both streams)
    double maxBytes = 0;  // the largest frame (the IDR, mostly)
    double encodeMs = 0;  // mean a pair
    double decodeMs = 0;
};

// The drag's views: `start`, then rotated about y by stepDeg a frame from its own rotation.
std::vector<proto::View> dragViews(const proto::View& start, int frames, double stepDeg);

// Streams `frames` (8-bit pairs of one size) in order through fresh encoders at row's codec, preset and
// rate (30 fps, frames at that pace: no real-time rate scaling) and decoders, and calls
// shown(f, pair) with what a client decodes of frame f. An encoder or decoder error ends it.
proto::Result<VideoStreamed> streamDrag(
    const VideoRow& row, const std::vector<payload::StereoPair>& frames,
    const std::function<void(std::size_t, const payload::StereoPair&)>& shown);

}  // namespace slabcast::bench
