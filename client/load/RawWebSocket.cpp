#include "RawWebSocket.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::load {

RawWebSocket::~RawWebSocket() {
    close();
}

bool RawWebSocket::connect(const std::string& host, int port, int ioTimeoutMs, int receiveBufferBytes) {
    close();
    mBuffer.clear();
    mFd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (mFd < 0) {
        return false;
    }
    const timeval tv{ioTimeoutMs / 1000, (ioTimeoutMs % 1000) * 1000};
    ::setsockopt(mFd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    ::setsockopt(mFd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    if (receiveBufferBytes > 0) {
        ::setsockopt(mFd, SOL_SOCKET, SO_RCVBUF, &receiveBufferBytes, sizeof receiveBufferBytes);
    }
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(port));
    if (::inet_pton(AF_INET, host == "localhost" ? "127.0.0.1" : host.c_str(), &addr.sin_addr) != 1 ||
        ::connect(mFd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
        close();
        return false;
    }
    return true;
}

bool RawWebSocket::sendRaw(std::string_view bytes) {
    while (!bytes.empty() && mFd >= 0) {
        const ssize_t n = ::send(mFd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n <= 0) {
            return false;
        }
        bytes.remove_prefix(static_cast<std::size_t>(n));
    }
    return mFd >= 0;
}

bool RawWebSocket::handshake(const std::string& host, int port, const std::string& token) {
    const proto::Endpoint& e = proto::endpoint();
    std::string path = e.path;
    if (!token.empty()) {
        path += "?" + e.tokenQueryParameter + "=" + token;
    }
    const std::string request = "GET " + path + " HTTP/1.1\r\nHost: " + host + ":" + std::to_string(port) +
                                "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                                "Sec-WebSocket-Key: c2xhYmNhc3Qtc29hay1rZXk=\r\nSec-WebSocket-Version: 13\r\n"
                                "Sec-WebSocket-Protocol: " +
                                e.subprotocol + "\r\n\r\n";
    if (!sendRaw(request)) {
        return false;
    }
    static constexpr std::string_view END = "\r\n\r\n";
    for (int reads = 0; reads < 64; ++reads) {
        const std::string_view seen(reinterpret_cast<const char*>(mBuffer.data()), mBuffer.size());
        if (const auto end = seen.find(END); end != std::string_view::npos) {
            const bool ok = seen.substr(0, 13).find(" 101") != std::string_view::npos;
            mBuffer.erase(mBuffer.begin(), mBuffer.begin() + static_cast<long>(end + END.size()));
            return ok;
        }
        if (mBuffer.size() > 16384 || !fill(mBuffer.size() + 1)) {
            return false;
        }
    }
    return false;
}

bool RawWebSocket::sendFrame(uint8_t opcode, std::string_view payload, bool fin, long long declaredLength) {
    std::string frame;
    frame.push_back(static_cast<char>((fin ? 0x80 : 0x00) | (opcode & 0x0f)));
    const uint64_t length = declaredLength >= 0 ? static_cast<uint64_t>(declaredLength) : payload.size();
    if (length < 126) {
        frame.push_back(static_cast<char>(0x80 | length));
    } else if (length <= 0xffff) {
        frame.push_back(static_cast<char>(0x80 | 126));
        frame.push_back(static_cast<char>(length >> 8));
        frame.push_back(static_cast<char>(length & 0xff));
    } else {
        frame.push_back(static_cast<char>(0x80 | 127));
        for (int b = 7; b >= 0; --b) {
            frame.push_back(static_cast<char>((length >> (8 * b)) & 0xff));
        }
    }
    // xorshift: masks only need to differ between frames, not be secret, for a test client.
    mMaskState ^= mMaskState << 13;
    mMaskState ^= mMaskState >> 17;
    mMaskState ^= mMaskState << 5;
    const uint32_t mask = mMaskState;
    char key[4];
    std::memcpy(key, &mask, 4);
    frame.append(key, 4);
    for (std::size_t i = 0; i < payload.size(); ++i) {
        frame.push_back(static_cast<char>(payload[i] ^ key[i % 4]));
    }
    return sendRaw(frame);
}

bool RawWebSocket::fill(std::size_t bytes) {
    uint8_t chunk[65536];
    while (mBuffer.size() < bytes && mFd >= 0) {
        const ssize_t n = ::recv(mFd, chunk, sizeof chunk, 0);
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n <= 0) {
            return false;
        }
        mBuffer.insert(mBuffer.end(), chunk, chunk + n);
    }
    return mBuffer.size() >= bytes;
}

std::optional<RawWebSocket::Message> RawWebSocket::readMessage(std::size_t maxBytes) {
    Message message;
    bool started = false;
    for (int frames = 0; frames < 1 << 20; ++frames) {
        if (!fill(2)) {
            return std::nullopt;
        }
        const bool fin = (mBuffer[0] & 0x80) != 0;
        const uint8_t opcode = mBuffer[0] & 0x0f;
        if ((mBuffer[1] & 0x80) != 0) {
            return std::nullopt;  // servers never mask
        }
        uint64_t length = mBuffer[1] & 0x7f;
        std::size_t header = 2;
        if (length == 126 || length == 127) {
            const std::size_t extra = length == 126 ? 2 : 8;
            if (!fill(2 + extra)) {
                return std::nullopt;
            }
            length = 0;
            for (std::size_t b = 0; b < extra; ++b) {
                length = (length << 8) | mBuffer[2 + b];
            }
            header += extra;
        }
        if (length > maxBytes || message.payload.size() + length > maxBytes || !fill(header + length)) {
            return std::nullopt;
        }
        const auto begin = mBuffer.begin() + static_cast<long>(header);
        const auto end = begin + static_cast<long>(length);
        if (opcode == Ping) {
            const std::string body(begin, end);
            mBuffer.erase(mBuffer.begin(), end);
            sendFrame(Pong, body);
            continue;
        }
        if (opcode >= Close) {
            mBuffer.erase(mBuffer.begin(), end);
            if (opcode == Close) {
                return std::nullopt;
            }
            continue;
        }
        if (!started) {
            message.opcode = opcode;
            started = true;
        }
        message.payload.insert(message.payload.end(), begin, end);
        mBuffer.erase(mBuffer.begin(), end);
        if (fin) {
            return message;
        }
    }
    return std::nullopt;
}

bool RawWebSocket::readSome(std::size_t bytes) {
    mBuffer.clear();
    return fill(bytes);
}

void RawWebSocket::vanish() {
    if (mFd >= 0) {
        const linger reset{1, 0};
        ::setsockopt(mFd, SOL_SOCKET, SO_LINGER, &reset, sizeof reset);
    }
    close();
}

void RawWebSocket::close() {
    if (mFd >= 0) {
        ::close(mFd);
        mFd = -1;
    }
}

}  // namespace slabcast::load
