#include "VideoDrag.hpp"

#include <algorithm>
#include <chrono>
#include <memory>

#include "slabcast/payload/VideoDecoder.hpp"
#include "slabcast/payload/VideoEncoder.hpp"
#include "slabcast/payload/Vp9Encoder.hpp"

namespace slabcast::bench {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// One eye as a stereo pair's left (a stream of one eye: the "two streams" layout, mono frames).
payload::StereoPair eyeAlone(const payload::GreyImage& eye) {
    return {eye, {}};
}

using EncodeFn = std::function<proto::Result<payload::VideoFrame>(const payload::StereoPair&, bool mono)>;

// A fresh stream's encoder at the row's codec and settings, at `kbps`.
EncodeFn makeEncoder(const VideoRow& row, int kbps) {
    if (row.codec == payload::VideoCodec::Vp9) {
        payload::Vp9Options options;
        options.bitrateKbps = kbps;
        options.cpuUsed = row.vp9CpuUsed;
        options.aqMode = row.vp9AqMode;
        auto encoder = std::make_shared<payload::Vp9Encoder>(options);
        return [encoder](const payload::StereoPair& pair, bool mono) {
            return encoder->encode(pair, mono, false);
        };
    }
    payload::VideoOptions options;
    options.preset = row.preset;
    options.bitrateKbps = kbps;
    auto encoder = std::make_shared<payload::VideoEncoder>(options);
    return
        [encoder](const payload::StereoPair& pair, bool mono) { return encoder->encode(pair, mono, false); };
}

}  // namespace

std::vector<proto::View> dragViews(const proto::View& start, int frames, double stepDeg) {
    std::vector<proto::View> views;
    for (int f = 0; f < frames; ++f) {
        proto::View v = start;
        v.rotation.yDeg = start.rotation.yDeg + stepDeg * f;
        views.push_back(v);
    }
    return views;
}

proto::Result<VideoStreamed> streamDrag(
    const VideoRow& row, const std::vector<payload::StereoPair>& frames,
    const std::function<void(std::size_t, const payload::StereoPair&)>& shown) {
    const int kbps = row.twoStreams ? row.kbps / 2 : row.kbps;  // the same total rate either way
    const int streams = row.twoStreams ? 2 : 1;
    std::vector<EncodeFn> encoders;
    std::vector<std::unique_ptr<payload::VideoDecoder>> decoders;
    for (int s = 0; s < streams; ++s) {
        encoders.push_back(makeEncoder(row, kbps));
        decoders.push_back(std::make_unique<payload::VideoDecoder>(row.codec));
    }
    VideoStreamed m;
    if (frames.empty()) {
        return m;
    }
    const int width = frames.front().left.width;
    const int height = frames.front().left.height;
    for (std::size_t f = 0; f < frames.size(); ++f) {
        payload::StereoPair decodedPair;
        double bytes = 0;
        for (int s = 0; s < streams; ++s) {
            const auto t0 = Clock::now();
            auto frame = row.twoStreams
                             ? encoders[s](eyeAlone(s == 0 ? frames[f].left : frames[f].right), true)
                             : encoders[s](frames[f], false);
            m.encodeMs += msSince(t0);
            if (!frame) {
                return frame.error();
            }
            bytes += static_cast<double>(frame->bytes.size());
            const auto t1 = Clock::now();
            auto decoded = decoders[s]->decode(frame->bytes, frame->keyframe, width, height, row.twoStreams);
            m.decodeMs += msSince(t1);
            if (!decoded) {
                return decoded.error();
            }
            if (!row.twoStreams) {
                decodedPair = std::move(decoded.value());
            } else {
                (s == 0 ? decodedPair.left : decodedPair.right) = std::move(decoded->left);
            }
        }
        m.bytes += bytes;
        m.maxBytes = std::max(m.maxBytes, bytes);
        shown(f, decodedPair);
    }
    const auto n = static_cast<double>(frames.size());
    m.bytes /= n;
    m.encodeMs /= n;
    m.decodeMs /= n;
    return m;
}

}  // namespace slabcast::bench
