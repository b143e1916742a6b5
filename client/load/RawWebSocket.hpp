#pragma once
// A websocket client written on a bare TCP socket, for the soak's misbehaving clients: it can do
// what a well-behaved library never does -- send garbage before or instead of a handshake, declare
// a frame longer than it sends, split a message into one-byte fragments and never finish it, stop
// reading, or vanish with a TCP reset mid-pair. Client frames are masked as RFC 6455 requires.
// Every call is bounded by the socket's timeouts (no call blocks longer than `ioTimeoutMs`).
// One thread per object.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace slabcast::load {

class RawWebSocket {
  public:
    enum Opcode : uint8_t { Continuation = 0, Text = 1, Binary = 2, Close = 8, Ping = 9, Pong = 10 };
    struct Message {
        uint8_t opcode = 0;
        std::vector<uint8_t> payload;
    };

    RawWebSocket() = default;
    ~RawWebSocket();
    RawWebSocket(const RawWebSocket&) = delete;
    RawWebSocket& operator=(const RawWebSocket&) = delete;

    // A TCP connection to host:port. receiveBufferBytes > 0 shrinks the kernel's receive buffer (a
    // slow reader then pushes back on the server sooner).
    bool connect(const std::string& host, int port, int ioTimeoutMs, int receiveBufferBytes = 0);
    // The HTTP upgrade for the protocol's path and subprotocol (and token); true on 101.
    bool handshake(const std::string& host, int port, const std::string& token);
    bool sendRaw(std::string_view bytes);
    // One masked frame. declaredLength >= 0 puts that length in the header whatever is sent.
    bool sendFrame(uint8_t opcode, std::string_view payload, bool fin = true, long long declaredLength = -1);
    bool sendText(std::string_view text) { return sendFrame(Text, text); }
    // The next whole message (fragments joined; pings answered), or nothing on timeout, close or a
    // malformed frame. maxBytes bounds what it will buffer.
    std::optional<Message> readMessage(std::size_t maxBytes = std::size_t{64} << 20);
    // Reads and discards up to `bytes` (a slow reader's sip); false when the connection is gone.
    bool readSome(std::size_t bytes);
    // Closes with a TCP reset (SO_LINGER 0): the server sees the client vanish mid-stream.
    void vanish();
    void close();
    bool isOpen() const { return mFd >= 0; }

  private:
    bool fill(std::size_t bytes);
    int mFd = -1;
    std::vector<uint8_t> mBuffer;  // received, not yet consumed
    uint32_t mMaskState = 0x9e3779b9u;
};

}  // namespace slabcast::load
