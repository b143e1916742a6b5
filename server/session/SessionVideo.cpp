#include "session/SessionVideo.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::session {

namespace {

payload::VideoOptions options(int kbps) {
    payload::VideoOptions o;
    o.bitrateKbps = kbps;
    // The decoded picture, for measuring what the client is shown (VolumeCalibrations::measureShown).
    o.reconstruct = true;
    return o;
}

}  // namespace

std::chrono::milliseconds SessionVideo::keyframeInterval() {
    static const auto interval = std::chrono::milliseconds(proto::protocolDefinition()
                                                               .at("messages")
                                                               .at("client")
                                                               .at("keyframe")
                                                               .at("keyframe_interval_ms")
                                                               .get<int>());
    return interval;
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

proto::Result<payload::VideoFrame> SessionVideo::encode(const payload::StereoPair& pair, bool mono,
                                                        int kbps) {
    std::lock_guard lock(mMutex);
    const auto now = Clock::now();
    const bool key = mDropped || (mRequested && now - mLastKeyframe >= keyframeInterval());
    mEncoder.setBitrateKbps(kbps);
    auto frame = mEncoder.encode(pair, mono, key);
    if (frame && frame->keyframe) {
        // A new size's IDR serves a pending request too.
        mRequested = false;
        mDropped = false;
        mLastKeyframe = now;
        ++mKeyframes;
    }
    return frame;
}

std::optional<payload::StereoPair> videoRoundTrip(const payload::StereoPair& pair, bool mono, int kbps) {
    payload::VideoEncoder encoder(options(kbps));
    auto first = encoder.encode(pair, mono, true);
    auto second = first ? encoder.encode(pair, mono, false) : first;
    if (!second || !second->shown) {
        return std::nullopt;
    }
    return std::move(second->shown);
}

}  // namespace slabcast::session
