#include "ViewerSession.hpp"

#include "slabcast/connection/PairDecoder.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::viewer {

using nlohmann::json;
using proto::ErrorCode;
using proto::makeError;

namespace {
constexpr std::size_t MAX_TRACKED_SEQS = 512;
}

ViewerSession::ViewerSession(Config config, Sender send)
    : mConfig(std::move(config)), mSend(std::move(send)), mView(mConfig.view) {}

void ViewerSession::onConnected() {
    if (!mConnectedAt) {
        mConnectedAt = std::chrono::steady_clock::now();
    }
    mHello = json();
    mOpened = false;
    mSentAt.clear();
    mDecoder.reset();  // a new session's h264 stream starts at its own keyframe
}

uint32_t ViewerSession::nextSeq() {
    ++mSeq;
    mSentAt[mSeq] = std::chrono::steady_clock::now();
    while (mSentAt.size() > MAX_TRACKED_SEQS) {
        mSentAt.erase(mSentAt.begin());
    }
    return mSeq;
}

void ViewerSession::onText(const std::string& text) {
    json m;
    try {
        m = json::parse(text);
    } catch (const json::exception&) {
        mLastError = "the server sent text that is not JSON: " + text.substr(0, 80);
        return;
    }
    if (!m.is_object() || !m.contains("type") || !m["type"].is_string()) {
        mLastError = "the server sent a message without a type: " + text.substr(0, 80);
        return;
    }
    const std::string type = m["type"];
    if (type == "hello") {
        answerHello(m);
    } else if (type == "opened") {
        mOpened = true;
        mOpenedVolume = m.value("volume", mOpenedVolume);
        if (m.contains("view")) {
            // The server's full view is the truth (it may have filled in what we left out).
            proto::View v = proto::View::defaults();
            if (proto::applyViewPatch(v, m["view"])) {
                mView = v;
            }
        }
    } else if (type == "error") {
        const std::string code = m.value("code", "internal");
        const std::string message = m.value("message", "");
        if (code == "unknown_volume" && !mOpened) {
            mFatal = makeError(ErrorCode::UnknownVolume, "the server refused the volume: " + message);
        }
        mLastError = code + ": " + message;
    } else if (type == "stats") {
        mLink = m.value("link", json());
    }
    // pong, settings: nothing to do (unknown types are ignored: the protocol may grow).
}

void ViewerSession::answerHello(const json& hello) {
    mHello = hello;
    const int version = hello.value("protocol_version", 0);
    if (hello.value("protocol", std::string()) != proto::endpoint().subprotocol ||
        version != proto::protocolVersion()) {
        mFatal = makeError(ErrorCode::Unsupported,
                           "the server speaks protocol " + hello.value("protocol", std::string("?")) +
                               " version " + std::to_string(version) + "; this viewer speaks " +
                               proto::endpoint().subprotocol + " version " +
                               std::to_string(proto::protocolVersion()) +
                               ": use a viewer of the server's release");
        return;
    }
    const json volumes = hello.value("volumes", json::array());
    std::string ids;
    mVolumeInfo = json();
    for (const auto& v : volumes) {
        const std::string id = v.value("id", "");
        ids += (ids.empty() ? "" : ", ") + id;
        if ((mConfig.volumeId.empty() && mVolumeInfo.is_null()) || id == mConfig.volumeId) {
            mVolumeInfo = v;
        }
    }
    if (mVolumeInfo.is_null()) {
        mFatal = makeError(ErrorCode::UnknownVolume,
                           volumes.empty() ? std::string("the server's catalogue is empty")
                                           : "volume \"" + mConfig.volumeId +
                                                 "\" is not in the server's catalogue (" + ids + ")");
        return;
    }
    if (mConfig.settings.is_object()) {
        json s = mConfig.settings;
        s["type"] = "settings";
        mSend(s.dump());
    }
    // The whole view, not a patch: after a reconnection the reader sees what they saw before.
    json open = {{"type", "open"},
                 {"volume", mVolumeInfo.value("id", "")},
                 {"view", proto::viewToJson(mView)},
                 {"seq", nextSeq()}};
    mSend(open.dump());
}

proto::Result<uint32_t> ViewerSession::changeView(const json& patchIn, const std::string& preset) {
    const json patch = patchIn.is_null() ? json::object() : patchIn;  // {} in C++ is null, not an object
    proto::View updated = mView;
    if (!preset.empty()) {
        const auto p = proto::findWindowPreset(preset);
        if (!p) {
            return makeError(ErrorCode::BadField, "no window preset named " + preset);
        }
        if (auto r = proto::applyViewPatch(updated, proto::presetViewPatch(*p)); !r) {
            return r.error();
        }
    }
    if (auto r = proto::applyViewPatch(updated, patch); !r) {
        return r.error();
    }
    mView = updated;
    if (!mOpened) {
        return mSeq;  // sent whole with the next open
    }
    const uint32_t seq = nextSeq();
    json m = {{"type", "view"}, {"seq", seq}, {"view", patch}};
    if (!preset.empty()) {
        m["preset"] = preset;
    }
    mSend(m.dump());
    return seq;
}

void ViewerSession::sendSettings(const json& settings) {
    mConfig.settings = settings;
    json s = settings;
    s["type"] = "settings";
    if (!mHello.is_null()) {
        mSend(s.dump());
    }
}

proto::Result<ShownPair> ViewerSession::decodePair(const std::vector<uint8_t>& message) {
    auto pair = mDecoder.decode(message);
    if (!pair) {
        // An h264 frame that did not decode: the server sends a keyframe when asked.
        if (auto request = mDecoder.keyframeRequest(std::chrono::steady_clock::now())) {
            mSend(*request);
        }
        return pair.error();
    }
    const auto& h = pair->header;
    mReceived.emplace_back(std::chrono::steady_clock::now(), message.size());
    ShownPair shown;
    shown.header = h;
    shown.images = std::move(pair->images);
    if (const auto it = mSentAt.find(h.seq); it != mSentAt.end()) {
        shown.latencyMs =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - it->second).count();
        mSentAt.erase(mSentAt.begin(), std::next(it));  // older commands are answered by this pair too
    }
    if (!mFirstPairMs && mConnectedAt) {
        mFirstPairMs =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - *mConnectedAt)
                .count();
    }
    return shown;
}

void ViewerSession::pollStats(std::chrono::steady_clock::time_point now) {
    // Once a second: well within the server's command rate, and a stats reply renders nothing.
    if (!mOpened || (mLastStatsRequest && now - *mLastStatsRequest < std::chrono::seconds(1))) {
        return;
    }
    mLastStatsRequest = now;
    mSend(json{{"type", "stats"}}.dump());
}

std::optional<ViewerSession::Received> ViewerSession::received(std::chrono::steady_clock::time_point now) {
    while (!mReceived.empty() && now - mReceived.front().first > std::chrono::seconds(1)) {
        mReceived.pop_front();
    }
    if (mReceived.empty()) {
        return std::nullopt;
    }
    double total = 0;
    for (const auto& [at, bytes] : mReceived) {
        total += static_cast<double>(bytes);
    }
    return Received{total / static_cast<double>(mReceived.size()), total * 8};
}

std::optional<std::string> ViewerSession::takeLastError() {
    auto e = std::move(mLastError);
    mLastError.reset();
    return e;
}

}  // namespace slabcast::viewer
