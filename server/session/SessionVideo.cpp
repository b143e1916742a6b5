#include "session/SessionVideo.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::session {

namespace {

// Where output pixel i of n samples a line of `size` (bilinear, pixel centres on pixel centres,
// edges clamped): the two source pixels and the second one's weight.
struct Tap {
    int a, b;
    float w;
};
std::vector<Tap> taps(int size, int n) {
    std::vector<Tap> out(static_cast<std::size_t>(n));
    const double scale = static_cast<double>(size) / n;
    for (int i = 0; i < n; ++i) {
        const double f = std::clamp((i + 0.5) * scale - 0.5, 0.0, size - 1.0);
        const int a = static_cast<int>(f);
        out[static_cast<std::size_t>(i)] = {a, std::min(a + 1, size - 1), static_cast<float>(f - a)};
    }
    return out;
}

// Bilinear, separable: each source row across, then the rows down (per frame: keep it cheap).
payload::GreyImage upscaled(const payload::GreyImage& image, int width, int height) {
    payload::GreyImage out{width, height, image.bits,
                           std::vector<uint16_t>(static_cast<std::size_t>(width) * height)};
    const std::vector<Tap> across = taps(image.width, width);
    const std::vector<Tap> down = taps(image.height, height);
    std::vector<float> rows(static_cast<std::size_t>(width) * image.height);
    for (int y = 0; y < image.height; ++y) {
        const uint16_t* src = image.pixels.data() + static_cast<std::size_t>(y) * image.width;
        float* dst = rows.data() + static_cast<std::size_t>(y) * width;
        for (int x = 0; x < width; ++x) {
            const Tap& t = across[static_cast<std::size_t>(x)];
            dst[x] = static_cast<float>(src[t.a]) + t.w * static_cast<float>(src[t.b] - src[t.a]);
        }
    }
    for (int y = 0; y < height; ++y) {
        const Tap& t = down[static_cast<std::size_t>(y)];
        const float* a = rows.data() + static_cast<std::size_t>(t.a) * width;
        const float* b = rows.data() + static_cast<std::size_t>(t.b) * width;
        uint16_t* dst = out.pixels.data() + static_cast<std::size_t>(y) * width;
        for (int x = 0; x < width; ++x) {
            dst[x] = static_cast<uint16_t>(a[x] + t.w * (b[x] - a[x]) + 0.5f);
        }
    }
    return out;
}

payload::VideoOptions options(int kbps) {
    payload::VideoOptions o;
    o.bitrateKbps = kbps;
    // Each frame's loss, which its header's error adds to its step's (RenderWorker::encodeVideoJob).
    o.measureLoss = true;
    o.realTime = true;
    // One thread: two sliced threads were slower in LinkTest on a loaded 2-core machine, and slices
    // cost compression (server/app-bench/EncodeBench.md).
    o.threads = 1;
    return o;
}

}  // namespace

std::chrono::milliseconds SessionVideo::keyframeInterval() {
    return proto::keyframeInterval();
}

int SessionVideo::bitrateKbps(double linkBytesPerSecond) {
    if (linkBytesPerSecond <= 0) {
        return DEFAULT_KBPS;
    }
    const double kbps = LINK_SHARE * linkBytesPerSecond * 8 / 1000;
    return std::clamp(static_cast<int>(std::lround(kbps)), MIN_KBPS, MAX_KBPS);
}

SessionVideo::SessionVideo() : mEncoder(options(DEFAULT_KBPS)) {}

void SessionVideo::requestKeyframe() {
    std::lock_guard lock(mMutex);
    mRequested = true;
}

void SessionVideo::droppedFrame() {
    std::lock_guard lock(mMutex);
    mDropped = true;
}

uint64_t SessionVideo::keyframes() const {
    std::lock_guard lock(mMutex);
    return mKeyframes;
}

proto::Result<payload::VideoFrame> SessionVideo::encode(const payload::StereoPair& pair, bool mono, int kbps,
                                                        double paceMs, int width, int height) {
    std::lock_guard lock(mMutex);
    const auto now = Clock::now();
    const bool key = mDropped || (mRequested && now - mLastKeyframe >= keyframeInterval());
    mEncoder.setBitrateKbps(kbps);
    mEncoder.setPaceMs(paceMs);
    const bool smaller = pair.left.width != width || pair.left.height != height;
    auto frame = smaller
                     ? mEncoder.encode({upscaled(pair.left, width, height),
                                        mono ? payload::GreyImage{} : upscaled(pair.right, width, height)},
                                       mono, key)
                     : mEncoder.encode(pair, mono, key);
    if (frame && frame->keyframe) {
        // A new size's IDR serves a pending request too.
        mRequested = false;
        mDropped = false;
        mLastKeyframe = now;
        ++mKeyframes;
    }
    return frame;
}

}  // namespace slabcast::session
