#pragma once
// Many websocket handshakes at once against 127.0.0.1, on raw sockets (one lws client each would be
// a thread and a context each): every socket connects and sends its upgrade request before any
// answer is read, then the status line and headers of every answer are read within one deadline.
// Accepted sockets stay open, as sessions, until the storm is destroyed.

#include <chrono>
#include <string>
#include <vector>

namespace slabcast::testing {

class HandshakeStorm {
  public:
    struct Answer {
        int status = 0;      // 101, 503, ...; 0: no answer before the deadline, or the socket failed
        std::string reason;  // the body of a refusal, as far as it came before the deadline
    };

    // Opens `count` sockets and sends each the upgrade request of the slabcast subprotocol on /stream.
    HandshakeStorm(int port, int count);
    ~HandshakeStorm();
    HandshakeStorm(const HandshakeStorm&) = delete;
    HandshakeStorm& operator=(const HandshakeStorm&) = delete;

    // Reads every socket's answer until all are in or the timeout passes. A refusal's body is read
    // until the server closes that socket (or the deadline).
    const std::vector<Answer>& answers(std::chrono::milliseconds timeout);

  private:
    std::vector<int> mSockets;
    std::vector<Answer> mAnswers;
};

}  // namespace slabcast::testing
