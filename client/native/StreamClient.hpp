#pragma once
// The viewer's websocket connection to slabcast-server: one libwebsockets client context served by its
// own thread. It only moves bytes: control messages in and out as text, pair frames in as binary. The
// protocol (hello, open, view) is ViewerSession's, on the caller's thread.
//
// Threads: start(), sendText(), takeEvents(), takeLatestPair() and waitForActivity() may be called
// from any one other thread; the lws thread hands what arrives over through a locked inbox and is
// woken for outgoing text with lws_cancel_service(), the only lws call that is safe from outside.
// Newest pair only: a pair that arrives before the previous one was taken replaces it (and is counted
// in pairsReplaced), so a slow viewer never builds a backlog.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "slabcast/proto/ReconnectBackoff.hpp"
#include "slabcast/proto/Result.hpp"

struct lws;
struct lws_context;

namespace slabcast::viewer {

// ws://HOST:PORT[/PATH] or wss://...; the path defaults to the protocol's endpoint (/stream).
struct ServerAddress {
    std::string host;
    int port = 0;
    bool tls = false;
    std::string path;
};
proto::Result<ServerAddress> parseServerAddress(std::string_view url);
// The path with the protocol's ?volume=ID added (percent-encoded; &volume= when it has a query
// already), so that a router in front of several servers can send the session to one that holds
// the volume before the websocket opens (proto/PROTOCOL.md "Transport").
std::string pathWithVolume(const std::string& path, const std::string& volumeId);

class StreamClient {
  public:
    struct Options {
        ServerAddress address;
        std::string token;             // empty: none; sent as the subprotocol slabcast.token.T
        bool reconnect = true;         // false: the first failure or close is final
        bool allowSelfSigned = false;  // wss only
    };
    struct Event {
        enum class Kind { Connected, Text, Disconnected, Failed };
        Kind kind = Kind::Text;
        std::string text;  // the message (Text) or why (Disconnected, Failed)
    };

    explicit StreamClient(Options options);
    ~StreamClient();
    StreamClient(const StreamClient&) = delete;
    StreamClient& operator=(const StreamClient&) = delete;

    // Creates the lws context and starts connecting. `notify` (optional) runs on the lws thread
    // whenever an event or a pair arrives, e.g. to wake a GUI event loop.
    proto::Result<void> start(std::function<void()> notify = {});

    // Queued and sent in order while connected; dropped when the connection closes (the session
    // restores its state on the next connection).
    void sendText(std::string text);
    std::vector<Event> takeEvents();
    std::optional<std::vector<uint8_t>> takeLatestPair();
    // Blocks until an event or a pair is waiting, or the timeout passes; true when one is.
    bool waitForActivity(std::chrono::milliseconds timeout);

    uint64_t pairsReceived() const;
    uint64_t pairsReplaced() const;
    // The back-off before the next reconnection attempt: 250 ms, doubling to 8 s, reset by a success
    // (proto::ReconnectBackoff).
    std::chrono::milliseconds currentBackoff() const;

    // lws callbacks; public for the C tables only.
    int callback(lws* wsi, int reason, void* in, std::size_t len);
    void onReconnectTimer();

  private:
    void serviceLoop();
    void connectNow();
    void scheduleReconnect(const std::string& why);
    void pushEvent(Event event);

    Options mOptions;
    std::function<void()> mNotify;
    lws_context* mContext = nullptr;
    lws* mWsi = nullptr;  // lws thread only
    std::thread mThread;
    struct Timer;
    std::unique_ptr<Timer> mTimer;
    std::string mSubprotocols;
    std::vector<unsigned char> mRx;           // lws thread only
    std::vector<unsigned char> mWriteBuffer;  // lws thread only
    proto::ReconnectBackoff mBackoff;

    mutable std::mutex mMutex;
    std::condition_variable mActivity;
    std::deque<Event> mEvents;
    std::optional<std::vector<uint8_t>> mLatestPair;
    std::deque<std::string> mOutbox;
    bool mOpen = false;
    bool mStop = false;
    uint64_t mPairsReceived = 0;
    uint64_t mPairsReplaced = 0;
};

}  // namespace slabcast::viewer
