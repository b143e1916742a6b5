#include "slabcast/connection/StreamDecoder.hpp"

#include <nlohmann/json.hpp>

#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::connection {

StreamDecoder::StreamDecoder() = default;

StreamDecoder::~StreamDecoder() = default;

void StreamDecoder::reset() {
    mVideo.reset();
    mNeedKeyframe = false;
    mLastRequest.reset();
}

proto::Result<ReceivedPair> StreamDecoder::decode(std::span<const uint8_t> message) {
    auto frame = proto::decodeFrame(message);
    if (!frame) {
        return frame.error();
    }
    const proto::FrameHeader& h = frame->header;
    if (h.encoding != proto::Encoding::H264) {
        return decodePair(message);
    }
    if (!mVideo) {
        mVideo = std::make_unique<payload::VideoDecoder>();
    }
    auto images =
        mVideo->decode(frame->left, (h.flags & proto::FRAME_KEYFRAME) != 0, static_cast<int>(h.width),
                       static_cast<int>(h.height), (h.flags & proto::FRAME_MONO) != 0);
    if (!images) {
        mVideoErrors++;
        mNeedKeyframe = true;
        return proto::makeError(images.error().code, "video: " + images.error().message);
    }
    mNeedKeyframe = false;
    return ReceivedPair{h, std::move(images.value())};
}

std::optional<std::string> StreamDecoder::keyframeRequest(Clock::time_point now) {
    if (!mNeedKeyframe || (mLastRequest && now - *mLastRequest < proto::keyframeInterval())) {
        return std::nullopt;
    }
    mLastRequest = now;
    return nlohmann::json{{"type", "keyframe"}}.dump();
}

}  // namespace slabcast::connection
