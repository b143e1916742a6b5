#pragma once
// One websocket session's state on the lws service thread (never touched by another thread; the
// render thread sees only the session's slot in RenderService).

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "session/RenderService.hpp"

struct lws;

namespace slabcast::net {

struct Connection {
    uint64_t id = 0;  // RenderService session id
    lws* wsi = nullptr;

    // The message being received (fragments are joined up to the size limit).
    std::string rx;
    bool rxBinary = false;
    bool rxTooLarge = false;
    std::size_t rxBytes = 0;

    std::deque<std::string> textOut;  // replies and errors, bounded (MAX_QUEUED_TEXT)
    bool pairReady = false;           // RenderService has something for this session
    std::vector<unsigned char> writeBuffer;

    session::SessionRequest request;
    bool opened = false;

    // Command rate limit: a token bucket.
    double tokens = 0;
    std::chrono::steady_clock::time_point lastRefill{};

    uint32_t frameId = 0;
    std::chrono::steady_clock::time_point started{};

    struct Stats {
        uint64_t commands = 0;
        uint64_t views = 0;
        uint64_t pairsFinal = 0;
        uint64_t pairsInteractive = 0;
        uint64_t distinctSeqsSent = 0;
        uint64_t bytesSent = 0;
        uint64_t errors = 0;
        uint64_t droppedText = 0;
        // Interactive pairs by the quality ladder step that made them (the last: not on the ladder),
        // and the last pair's step and measured error, for stats.
        std::array<uint64_t, 16> interactiveBySetting{};
        int lastSetting = -1;
        double lastErrorCounts = 0;
        uint64_t renderUs = 0;
        uint64_t encodeUs = 0;
        uint32_t lastSeqSent = 0;
        bool sentAny = false;
    } stats;
};

}  // namespace slabcast::net
