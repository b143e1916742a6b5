#pragma once
// What the connection library's tests share: a context serviced on the test's own thread until a
// condition holds (a timer bounds every wait, so no sleep and no unbounded loop), a recorder of a
// WebSocketConnection's events, and a loopback port where nothing listens.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "slabcast/connection/ClientContext.hpp"
#include "slabcast/connection/ClientTimer.hpp"
#include "slabcast/connection/WebSocketConnection.hpp"

namespace slabcast::connection {

inline std::unique_ptr<ClientContext> makeContext() {
    ClientContext::logErrorsOnly();
    auto context = ClientContext::create({});
    EXPECT_TRUE(context.hasValue()) << (context ? "" : context.error().message);
    return context ? std::move(context.value()) : nullptr;
}

// Services the context on this thread until `done` or the timeout.
inline bool serviceUntil(ClientContext& context, const std::function<bool()>& done,
                         std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
    bool late = false;
    ClientTimer deadline(context);
    deadline.start(timeout, [&] { late = true; });
    while (!done() && !late) {
        if (context.service() < 0) {
            break;
        }
    }
    return done();
}

// Everything a connection's handler was told, in order.
struct Recorder {
    int opened = 0;
    std::vector<std::string> texts;
    std::vector<std::vector<uint8_t>> messages;
    std::vector<WebSocketConnection::Loss> losses;

    WebSocketConnection::Handler handler() {
        WebSocketConnection::Handler h;
        h.opened = [this] { ++opened; };
        h.text = [this](std::string_view text) { texts.emplace_back(text); };
        h.binary = [this](std::span<const uint8_t> m) { messages.emplace_back(m.begin(), m.end()); };
        h.lost = [this](const WebSocketConnection::Loss& loss) { losses.push_back(loss); };
        return h;
    }
};

// A loopback port bound to a socket that does not listen: a connection to it is refused at once.
// With listen (and nobody accepting), the kernel completes the handshake and nothing ever answers.
class LoopbackPort {
  public:
    explicit LoopbackPort(bool listening) {
        mFd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        socklen_t size = sizeof addr;
        if (mFd < 0 || ::bind(mFd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
            (listening && ::listen(mFd, 4) != 0) ||
            ::getsockname(mFd, reinterpret_cast<sockaddr*>(&addr), &size) != 0) {
            ADD_FAILURE() << "cannot bind a loopback socket";
            return;
        }
        mPort = ntohs(addr.sin_port);
    }
    ~LoopbackPort() {
        if (mFd >= 0) {
            ::close(mFd);
        }
    }
    LoopbackPort(const LoopbackPort&) = delete;
    LoopbackPort& operator=(const LoopbackPort&) = delete;
    int port() const { return mPort; }

  private:
    int mFd = -1;
    int mPort = 0;
};

}  // namespace slabcast::connection
