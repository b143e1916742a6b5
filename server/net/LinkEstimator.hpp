#pragma once
// One session's link, as its socket reports it: the delivery rate, the bytes still queued and the
// delay they make, and whether the next pair may be written now (congestion control, issue 24).
//
// StreamServer samples the session's TCP socket (SIOCOUTQ: bytes written and not yet acknowledged;
// SIOCOUTQNSD: of those, not yet sent; TCP_INFO: bytes acknowledged, round trip) before each pair it
// could write and on a timer while bytes are queued, and feeds the samples here. The rate is the
// acknowledged bytes over the time the socket had bytes queued and TCP held some of them back
// (unsent: the window or the pacing limited it, not a delayed ACK), both decaying with a time constant
// of RATE_WINDOW, so an idle link (nothing to send) does not lower it. A link that drains every
// write before the next sample is never the bottleneck: its rate stays 0 (unmeasured), and the
// render side fits nothing to it. A pair may be written when
// what is still queued is no more than the pipe holds (rate x the smallest round trip) plus
// QUEUE_SLACK of data: the bottleneck's queue stays about empty and at most about one pair is in
// flight beyond the one being written. Until the rate is known, one pair (the last written) may be
// queued. A pair not written waits in its session's outbox, where a newer pair replaces it (latest
// wins at the socket as at the render slot).
//
// No libwebsockets and no sockets here: plain arithmetic on samples, unit-tested alone
// (tests/net/LinkEstimatorTest.cpp). Not thread-safe: the lws service thread owns each one.

#include <chrono>
#include <cstddef>
#include <cstdint>

namespace slabcast::net {

class LinkEstimator {
  public:
    using Clock = std::chrono::steady_clock;

    static constexpr std::chrono::milliseconds RATE_WINDOW{500};
    static constexpr std::chrono::milliseconds QUEUE_SLACK{10};
    static constexpr std::size_t MIN_QUEUE_BYTES = 4096;
    static constexpr std::chrono::milliseconds MAX_RETRY{50};

    // What the socket reported at one moment.
    struct Sample {
        Clock::time_point at;
        uint64_t bytesAcked = 0;   // TCP_INFO tcpi_bytes_acked: acknowledged since the connection began
        uint64_t queuedBytes = 0;  // SIOCOUTQ: written, not yet acknowledged (in the pipe or queued)
        uint64_t unsentBytes = 0;  // SIOCOUTQNSD: written, not yet sent
        uint32_t rttUs = 0;        // TCP_INFO tcpi_rtt (smoothed); 0: unknown
        uint32_t minRttUs = 0;     // TCP_INFO tcpi_min_rtt; 0: unknown
    };

    struct Decision {
        bool write = true;
        std::chrono::microseconds retryIn{0};  // when !write: sample again then
    };

    void observe(const Sample& s);
    // A pair (or reply) of `bytes` was just written.
    void wrote(std::size_t bytes);
    // Whether the next pair may go into the socket now, from the last sample.
    Decision mayWrite() const;

    // Bytes a second the link delivered while it had something to deliver; 0: not measured (the
    // link never stayed busy from one sample to the next).
    double bytesPerSecond() const;
    // What is queued in the socket now (as last sampled, and written since), and the ms it takes the link to
    // deliver it.
    uint64_t queuedBytes() const { return mLast.queuedBytes + mWrittenSince; }
    double queueDelayMs() const;
    double rttMs() const { return mLast.rttUs / 1000.0; }
    double minRttMs() const { return mLast.minRttUs / 1000.0; }
    // The most bytes ever queued at a sample (a reader that stops reading leaves it at about a pair).
    uint64_t maxQueuedBytes() const { return mMaxQueued; }
    // The queue allowed before a pair is written (see the class comment).
    uint64_t allowedQueueBytes() const;

  private:
    bool mHave = false;
    Sample mLast;
    uint64_t mWrittenSince = 0;  // bytes written since mLast
    uint64_t mLastPairBytes = 0;
    double mBusyBytes = 0;  // decaying sums of acknowledged bytes and of busy seconds
    double mBusySeconds = 0;
    uint64_t mMaxQueued = 0;
};

}  // namespace slabcast::net
