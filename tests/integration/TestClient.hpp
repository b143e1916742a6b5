#pragma once
// A real libwebsockets client for the tests, with a synchronous face: connect, send, and wait (with a
// timeout) for the next message. It runs its own lws context on its own service thread; the test
// thread hands it work through a locked queue and lws_cancel_service().

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "slabcast/proto/FrameHeader.hpp"

struct lws;
struct lws_context;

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

    // lws callback; public for the C table only.
    int callback(lws* wsi, int reason, void* in, std::size_t len);

  private:
    TestClient() = default;
    void serviceLoop();

    lws_context* mContext = nullptr;
    lws* mWsi = nullptr;
    std::thread mThread;

    mutable std::mutex mMutex;
    std::condition_variable mChanged;
    enum class State { Connecting, Open, Failed, Closed } mState = State::Connecting;
    std::string mFailure;
    std::deque<Message> mInbox;
    std::deque<Message> mOutbox;
    bool mWantReading = true;
    bool mReading = true;
    bool mStop = false;
    int mCloseStatus = 0;
    std::string mCloseReason;
    bool mInMessage = false;  // service thread only
    bool mTorn = false;
    std::vector<unsigned char> mRx;
    std::vector<unsigned char> mWriteBuffer;
};

}  // namespace slabcast::testing
