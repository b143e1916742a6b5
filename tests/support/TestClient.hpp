#pragma once
// A real libwebsockets client for the tests, with a synchronous face: connect, send, and wait (with a
// timeout) for the next message. It is the clients' own connection (client/connection: a
// WebSocketConnection in a context of its own, on a ServiceThread), so the tests exercise what
// slabcast-view and slabcast-load use.
//
// Threads: the test's thread calls everything; the connection and its handlers live on the service
// thread, which fills the locked inbox and state, and gets its work through ClientContext::post().
// This class owns the context, the connection and the thread, and stops the thread first.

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

#include <nlohmann/json.hpp>

#include "slabcast/connection/ClientContext.hpp"
#include "slabcast/connection/ServiceThread.hpp"
#include "slabcast/connection/WebSocketConnection.hpp"
#include "slabcast/proto/FrameHeader.hpp"

namespace slabcast::testing {

class TestClient {
  public:
    struct Options {
        std::string path = "/stream";
        std::string subprotocols = "slabcast";  // the Sec-WebSocket-Protocol list
        std::string origin;
        bool tls = false;  // wss, accepting a self-signed certificate
    };
    struct Message {
        bool binary = false;
        std::string text;
        std::vector<uint8_t> data;
    };

    // Connects to 127.0.0.1:port; empty with `error` set when the server refuses or the timeout passes.
    static std::unique_ptr<TestClient> connect(int port, const Options& options, std::string* error = nullptr,
                                               std::chrono::milliseconds timeout = std::chrono::seconds(20));
    static std::unique_ptr<TestClient> connect(int port) { return connect(port, Options{}); }
    ~TestClient();

    void sendText(std::string text);
    void sendJson(const nlohmann::json& j) { sendText(j.dump()); }
    void sendBinary(std::vector<uint8_t> data);
    // Stops (false) or resumes (true) reading from the socket: a slow reader.
    void setReading(bool reading);

    std::optional<Message> next(std::chrono::milliseconds timeout = std::chrono::seconds(30));
    // The next text message (binary ones before it are dropped and counted in `skippedPairs`).
    std::optional<nlohmann::json> nextJson(std::chrono::milliseconds timeout = std::chrono::seconds(30),
                                           int* skippedPairs = nullptr);
    // The next pair frame (text messages before it fail the caller's expectations via `texts`).
    std::optional<Message> nextPair(std::chrono::milliseconds timeout = std::chrono::seconds(30),
                                    std::vector<std::string>* texts = nullptr);
    bool closed() const;
    // Waits for the connection to close (or fail); false when it is still open at the timeout.
    bool waitClosed(std::chrono::milliseconds timeout);
    // The server's close frame: its status (0: none came) and reason.
    int closeStatus() const;
    std::string closeReason() const;
    // The connection closed in the middle of a message (a torn pair or text): never dropped silently.
    bool tornMessage() const;

  private:
    TestClient() = default;
    void post(std::function<void(connection::WebSocketConnection&)> work);
    // The next message that is (binary) or is not a pair; each of the other kind before it goes to
    // `passed`.
    std::optional<Message> nextOfKind(bool binary, std::chrono::milliseconds timeout,
                                      const std::function<void(Message&)>& passed);

    // Destroyed in reverse: the thread stops first, then the connection goes, then the context.
    std::unique_ptr<connection::ClientContext> mContext;
    std::unique_ptr<connection::WebSocketConnection> mConnection;  // service thread only
    std::unique_ptr<connection::ServiceThread> mThread;

    mutable std::mutex mMutex;
    std::condition_variable mChanged;
    enum class State { Connecting, Open, Failed, Closed } mState = State::Connecting;
    std::string mFailure;
    std::deque<Message> mInbox;
    int mCloseStatus = 0;
    std::string mCloseReason;
    bool mTorn = false;
};

}  // namespace slabcast::testing
