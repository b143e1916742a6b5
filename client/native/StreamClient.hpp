#pragma once
// The viewer's websocket connection to slabcast-server: a connection::WebSocketConnection in a
// context of its own, serviced by a connection::ServiceThread. It only moves bytes: control messages
// in and out as text, pair frames in as binary. The protocol (hello, open, view) is ViewerSession's,
// on the caller's thread.
//
// Threads: start(), sendText(), takeEvents(), takeLatestPair() and waitForActivity() may be called
// from any one other thread; the service thread hands what arrives over through a locked inbox, and
// outgoing text goes to it with ClientContext::post() (lws_cancel_service(), the only lws call that
// is safe from outside). The connection lives on the service thread; this class owns the context,
// the connection and the thread, and stops the thread before the other two go.
// Newest pair only: a pair that arrives before the previous one was taken replaces it (and is counted
// in pairsReplaced), so a slow viewer never builds a backlog.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "slabcast/connection/ClientContext.hpp"
#include "slabcast/connection/ServerAddress.hpp"
#include "slabcast/connection/ServiceThread.hpp"
#include "slabcast/connection/WebSocketConnection.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::viewer {

using connection::parseServerAddress;
using connection::pathWithVolume;
using connection::ServerAddress;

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

    // Creates the context and starts connecting. `notify` (optional) runs on the service thread
    // whenever an event or a pair arrives, e.g. to wake a GUI event loop.
    proto::Result<void> start(std::function<void()> notify = {});

    // Sent in order while connected; dropped when the connection closes (the session restores its
    // state on the next connection).
    void sendText(std::string text);
    std::vector<Event> takeEvents();
    std::optional<std::vector<uint8_t>> takeLatestPair();
    // Blocks until an event or a pair is waiting, or the timeout passes; true when one is.
    bool waitForActivity(std::chrono::milliseconds timeout);

    uint64_t pairsReceived() const;
    uint64_t pairsReplaced() const;
    // The back-off before the next reconnection attempt: 250 ms, doubling to 8 s, reset by a success
    // (proto::ReconnectBackoff), as the connection had it at the last event.
    std::chrono::milliseconds currentBackoff() const;

  private:
    void pushEvent(Event event);
    void onLost(const connection::WebSocketConnection::Loss& loss);

    Options mOptions;
    std::function<void()> mNotify;
    // Destroyed in reverse: the thread stops first, then the connection goes, then the context.
    std::unique_ptr<connection::ClientContext> mContext;
    std::unique_ptr<connection::WebSocketConnection> mConnection;  // service thread only
    std::unique_ptr<connection::ServiceThread> mThread;

    mutable std::mutex mMutex;
    std::condition_variable mActivity;
    std::deque<Event> mEvents;
    std::optional<std::vector<uint8_t>> mLatestPair;
    bool mOpen = false;  // as the service thread last said
    uint64_t mPairsReceived = 0;
    uint64_t mPairsReplaced = 0;
    std::chrono::milliseconds mBackoff{0};
};

}  // namespace slabcast::viewer
