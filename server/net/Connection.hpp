#pragma once
// One websocket session on the lws service thread: its socket, the message being received and the
// buffer being written, around its lws-free protocol state (SessionState). Never touched by another
// thread.

#include <cstddef>
#include <string>
#include <vector>

#include "net/LinkEstimator.hpp"
#include "net/SessionState.hpp"

struct lws;

namespace slabcast::net {

struct Connection {
    lws* wsi = nullptr;
    SessionState session;

    // The message being received (fragments are joined up to the size limit).
    std::string rx;
    bool rxBinary = false;
    bool rxTooLarge = false;
    std::size_t rxBytes = 0;

    bool pairReady = false;             // RenderService has something for this session
    bool pairHeld = false;              // ... and it waits in the outbox for the link to drain
    LinkEstimator link;                 // what the socket says (congestion control)
    double reportedBytesPerSecond = 0;  // the rate last given to RenderService::setLinkRate
    bool closing = false;               // the server stops: close it at its next WRITEABLE
    std::vector<unsigned char> writeBuffer;
};

}  // namespace slabcast::net
