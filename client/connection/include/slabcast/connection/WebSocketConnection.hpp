#pragma once
// One websocket to a slabcast-server (or anything that speaks websocket) in a ClientContext: it
// connects with the subprotocol list (which carries the token: subprotocolsWithToken), the path
// (?volume=, ?token=) and the origin, sends text and binary messages from a queue, one lws_write per
// WRITEABLE callback with LWS_PRE headroom, joins fragments into whole messages for its handler, and
// after a loss reconnects with proto::ReconnectBackoff's wait (250 ms doubling to 8 s) as far as its
// ReconnectPolicy allows.
//
// Threads: every call, and every handler, on the context's service thread (or while nothing
// services it). A handler must not destroy the connection. The owner destroys the connection before
// the context; a connection destroyed while open leaves its socket to the context's destruction.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace slabcast::connection {

class ClientContext;

class WebSocketConnection {
  public:
    struct ReconnectPolicy {
        // Attempts to reopen a lost connection, per loss: 0 none (the first failure or close is
        // final), less than 0 without end.
        int attempts = 0;
        // true: an established websocket counts as a working connection (the back-off and the
        // attempts start afresh); false: only connectionWorked() says so (slabcast-load waits for
        // the session's first pair).
        bool resetWhenOpened = true;
    };
    struct Options {
        std::string host = "127.0.0.1";
        int port = 0;
        std::string path = "/stream";
        bool tls = false;
        bool allowSelfSigned = false;  // wss: a self-signed certificate, any host name
        std::string subprotocols;      // the Sec-WebSocket-Protocol list; empty: subprotocolsWithToken("")
        std::string origin;            // empty: no Origin header
        // A message longer than this closes the connection (0: no limit).
        std::size_t maxMessageBytes = 0;
        ReconnectPolicy reconnect;
    };
    // Why a connection went: a failed attempt (no websocket was established) or a closed websocket.
    struct Loss {
        bool failedToConnect = false;
        std::string why;          // lws's reason for a failed attempt; empty for a close
        unsigned httpStatus = 0;  // a refused handshake's HTTP status (0: none came)
        int closeStatus = 0;      // the server's close frame: status (0: none came) and reason
        std::string closeReason;
        bool tornMessage = false;  // it closed in the middle of a message
        bool closedByUs = false;   // close() asked for it
        bool retrying = false;     // a reconnection is scheduled, after retryIn
        std::chrono::milliseconds retryIn{0};
    };
    struct Handler {
        std::function<void()> opened;
        std::function<void(std::string_view text)> text;
        std::function<void(std::span<const uint8_t> message)> binary;
        std::function<void(const Loss& loss)> lost;
    };

    WebSocketConnection(ClientContext& context, Options options, Handler handler);
    ~WebSocketConnection();
    WebSocketConnection(const WebSocketConnection&) = delete;
    WebSocketConnection& operator=(const WebSocketConnection&) = delete;

    // Starts connecting (nothing while connecting or open); a failure is reported to `lost`, never
    // thrown.
    void open();
    // Closes at the next WRITEABLE, and reconnects no more.
    void close();
    // Queued and written in order while open; dropped when not open, and when the connection goes
    // (the owner's session restores its state on the next connection).
    void sendText(std::string text);
    void sendBinary(std::vector<uint8_t> data);
    // Stops (false) or resumes (true) reading from the socket (lws_rx_flow_control): a slow reader.
    void setReading(bool reading);
    // The path of the next attempt (e.g. with the volume, once a hello named it).
    void setPath(std::string path);
    // A session of this connection works: the back-off and the attempts start afresh (see
    // ReconnectPolicy::resetWhenOpened).
    void connectionWorked();

    bool isOpen() const;
    // The wait before the next reconnection after the one scheduled (proto::ReconnectBackoff::current).
    std::chrono::milliseconds currentBackoff() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace slabcast::connection
