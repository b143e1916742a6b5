#pragma once
// One websocket session's protocol state: what it asked for, its replies waiting to be written, its
// rate-limit bucket and its counters for `stats`. Plain data with no libwebsockets in it, so that
// SessionProtocol and its tests can drive a session without a socket. Owned by the session's
// Connection on the lws service thread (never touched by another thread; the render thread sees only
// the session's slot in RenderService).

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <string>
#include <utility>

#include "session/ServerMetrics.hpp"
#include "session/SessionRequest.hpp"

namespace slabcast::net {

struct SessionState {
    uint64_t id = 0;  // RenderService session id

    // Who and where, for the audit log and the per-identity counters (never for other logs).
    std::string identity;      // the token's name ("anonymous" on a server without tokens)
    std::string auditSession;  // this session's id in the audit log
    std::string peer;          // the socket's address, or the trusted proxy's X-Forwarded-For hop
    std::string auditVolume;   // the id of the volume open (empty: none yet)

    std::deque<std::string> textOut;  // replies and errors, bounded (SessionProtocol::MAX_QUEUED_TEXT)

    session::SessionRequest request;
    bool opened = false;
    std::string urlVolume;  // the handshake's ?volume=ID (empty: none); open must name the same

    // Command rate limit: a token bucket.
    double tokens = 0;
    std::chrono::steady_clock::time_point lastRefill{};

    uint32_t frameId = 0;  // of the last pair sent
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
        std::array<uint64_t, session::ServerMetrics::MAX_LADDER_STEPS + 1> interactiveBySetting{};
        int lastSetting = -1;
        double lastErrorCounts = 0;
        uint64_t renderUs = 0;
        uint64_t encodeUs = 0;
        uint32_t lastSeqSent = 0;
        bool sentAny = false;
        int lastJpegQuality = -1;    // of the last interactive JPEG pair (-1: none yet)
        int lastFinalEncoding = -1;  // of the last final pair (-1: none yet)
    } stats;

    // The link as the socket reports it (LinkEstimator), copied here by StreamServer for stats.
    struct Link {
        double bytesPerSecond = 0;  // 0: not measured yet
        uint64_t queuedBytes = 0;
        uint64_t maxQueuedBytes = 0;
        double queueDelayMs = 0;
        double rttMs = 0;
        double minRttMs = 0;
        uint64_t pairsHeld = 0;  // times a ready pair waited for the link to drain
        uint64_t acks = 0;
        double ackDelayMs = -1;  // -1: no ack yet
    } link;

    // The seqs of the pairs written and not yet acknowledged, oldest first, with when each was
    // written; bounded (SessionProtocol::MAX_UNACKED_PAIRS: a client that never acks loses nothing).
    std::deque<std::pair<uint32_t, std::chrono::steady_clock::time_point>> unacked;
    // h264 pairs written since the last ack: a client that acked and then stops acking while its
    // frames keep coming is taken not to decode them (SessionProtocol::VIDEO_UNACKED_LIMIT).
    uint32_t videoUnacked = 0;
};

}  // namespace slabcast::net
