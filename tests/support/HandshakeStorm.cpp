#include "HandshakeStorm.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <regex>

#include "ServerProcess.hpp"

namespace slabcast::testing {

namespace {

using Clock = std::chrono::steady_clock;

int connectAndAsk(int port) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) {
        return -1;
    }
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const std::string request = websocketUpgradeRequest();
    if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
        send(fd, request.data(), request.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(request.size())) {
        close(fd);
        return -1;
    }
    return fd;
}

}  // namespace

HandshakeStorm::HandshakeStorm(int port, int count) {
    mSockets.reserve(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) {
        mSockets.push_back(connectAndAsk(port));
    }
}

HandshakeStorm::~HandshakeStorm() {
    for (int fd : mSockets) {
        if (fd >= 0) {
            close(fd);
        }
    }
}

const std::vector<HandshakeStorm::Answer>& HandshakeStorm::answers(std::chrono::milliseconds timeout) {
    const std::size_t n = mSockets.size();
    std::vector<std::string> received(n);
    std::vector<bool> done(n, false);
    for (std::size_t i = 0; i < n; ++i) {
        done[i] = mSockets[i] < 0;
    }
    // An accepted socket is done at the end of its headers; a refused one when the server closes it.
    const auto finished = [&](std::size_t i) {
        const std::string& r = received[i];
        const bool headers = r.find("\r\n\r\n") != std::string::npos;
        return headers && r.rfind("HTTP/1.1 101", 0) == 0;
    };
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
        std::vector<pollfd> polls;
        std::vector<std::size_t> index;
        for (std::size_t i = 0; i < n; ++i) {
            if (!done[i]) {
                polls.push_back({mSockets[i], POLLIN, 0});
                index.push_back(i);
            }
        }
        if (polls.empty()) {
            break;
        }
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
        if (poll(polls.data(), polls.size(), static_cast<int>(std::max<long long>(left.count(), 0))) <= 0) {
            break;
        }
        for (std::size_t k = 0; k < polls.size(); ++k) {
            if ((polls[k].revents & (POLLIN | POLLHUP | POLLERR)) == 0) {
                continue;
            }
            const std::size_t i = index[k];
            char chunk[4096];
            const ssize_t got = recv(mSockets[i], chunk, sizeof chunk, 0);
            if (got <= 0) {
                done[i] = true;  // closed by the server: a refusal's end
                continue;
            }
            received[i].append(chunk, static_cast<std::size_t>(got));
            done[i] = finished(i);
        }
    }
    mAnswers.assign(n, {});
    for (std::size_t i = 0; i < n; ++i) {
        std::smatch m;
        if (std::regex_search(received[i], m, std::regex(R"(^HTTP/1\.[01] (\d{3}))"))) {
            mAnswers[i].status = std::stoi(m[1]);
        }
        const auto body = received[i].find("\r\n\r\n");
        if (mAnswers[i].status != 101 && body != std::string::npos) {
            mAnswers[i].reason = received[i].substr(body + 4);
        }
    }
    return mAnswers;
}

}  // namespace slabcast::testing
