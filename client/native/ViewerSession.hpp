#pragma once
// The viewer's side of the slabcast protocol, independent of how pairs are shown: answers hello with
// open (the configured volume, or the catalogue's first, and the whole current view, so that a
// reconnection restores what the reader was looking at), keeps the view state and the command seq,
// turns view changes into view messages (checked locally against messages.json first), decodes pair
// frames and measures command-to-pair latency through the seq in the pair header.
//
// Thread: the caller's (the viewer's main thread); it sends through the function it is given.

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slabcast/connection/StreamDecoder.hpp"
#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/FrameHeader.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/Result.hpp"
#include "slabcast/proto/View.hpp"

namespace slabcast::viewer {

struct ShownPair {
    proto::FrameHeader header;
    payload::StereoPair images;
    std::optional<double> latencyMs;  // command sent to the first pair carrying its seq
};

class ViewerSession {
  public:
    struct Config {
        std::string volumeId;                        // empty: the catalogue's first volume
        proto::View view = proto::View::defaults();  // what the first open asks for
        nlohmann::json settings;                     // a settings message body (without type), or null
    };
    using Sender = std::function<void(std::string)>;

    ViewerSession(Config config, Sender send);

    // A new connection: forget the old one's hello and wait for the next.
    void onConnected();
    // A text message from the server. Hello is answered; errors are kept in lastError(). An answer
    // that ends the session for good (another protocol version, an unknown volume) sets fatalError().
    void onText(const std::string& text);
    // Decodes a pair frame; an error names what was wrong with it (the session goes on).
    proto::Result<ShownPair> decodePair(const std::vector<uint8_t>& message);

    // Applies a partial view locally and sends it; an invalid patch is refused here, nothing sent.
    // Returns the command's seq.
    proto::Result<uint32_t> changeView(const nlohmann::json& patch, const std::string& preset = {});
    void sendSettings(const nlohmann::json& settings);

    bool opened() const { return mOpened; }
    const proto::View& view() const { return mView; }
    const std::string& volumeId() const { return mOpenedVolume; }
    // The open volume's entry of hello.volumes (null before opened).
    const nlohmann::json& volumeInfo() const { return mVolumeInfo; }
    const nlohmann::json& hello() const { return mHello; }
    uint32_t lastSeq() const { return mSeq; }
    // From the first connection to the first pair decoded, ms (the time to a first picture); empty
    // until then.
    std::optional<double> firstPairMs() const { return mFirstPairMs; }
    const std::optional<proto::Error>& fatalError() const { return mFatal; }
    // The newest error reply (cleared when taken).
    std::optional<std::string> takeLastError();

    // The link readout: asks for the server's stats once a second while a volume is open (call it
    // from the loop); link() is the last reply's link object (null before one), receivedBytes() the
    // pair frames received over the last second.
    void pollStats(std::chrono::steady_clock::time_point now);
    const nlohmann::json& link() const { return mLink; }
    struct Received {
        double bytesPerPair = 0;
        double bitsPerSecond = 0;
    };
    std::optional<Received> received(std::chrono::steady_clock::time_point now);

  private:
    void answerHello(const nlohmann::json& hello);
    uint32_t nextSeq();

    Config mConfig;
    Sender mSend;
    proto::View mView;
    nlohmann::json mHello;
    nlohmann::json mVolumeInfo;
    std::string mOpenedVolume;
    bool mOpened = false;
    uint32_t mSeq = 0;
    std::map<uint32_t, std::chrono::steady_clock::time_point> mSentAt;  // bounded: oldest dropped
    std::optional<proto::Error> mFatal;
    std::optional<std::string> mLastError;
    std::optional<std::chrono::steady_clock::time_point> mConnectedAt;
    std::optional<double> mFirstPairMs;
    connection::StreamDecoder mDecoder;  // one per connection: the h264 stream's decoder
    nlohmann::json mLink;
    std::optional<std::chrono::steady_clock::time_point> mLastStatsRequest;
    std::deque<std::pair<std::chrono::steady_clock::time_point, std::size_t>> mReceived;  // the last second's
};

}  // namespace slabcast::viewer
