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
// A bottleneck with a token bucket (tbf's burst, a cable modem's boost) lets the first bytes after a
// pause through at line rate, so busy intervals alone over-read it: on LinkTest's 5 Mbit/s tbf with
// its 16 KB burst they measured 4.7 to 6.3 Mbit/s from run to run, and the fit sized pairs for a
// link that was not there (p99 208 ms, half of the pairs halved). So the rate is also measured from
// pair to pair while the link is the limit: a pair written after the gate held it, following one
// that was held too, had the link busy from the write before to this one, the bucket empty, so the
// bytes acknowledged in between came at the sustained rate. Such a measurement caps the busy rate
// for SUSTAINED_FOR after it; then, with nothing held, the busy rate alone stands again, the pairs
// grow, and a held pair measures anew.
//
// Once the rate is measured the socket is paced at PACING_GAIN times it (SocketProbe's
// setPacingRate). Without a cap TCP sends a large pair (a lossless final, 160 to 250 KB) at the
// speed of the first hop, and a bottleneck whose buffer is smaller drops its tail: in LinkTest
// (tbf, 200 ms of buffer) BBR, which measured the veth's microseconds of round trip, paced at Gbit/s,
// lost 7 to 93 segments a drag and waited out a 364 ms retransmission timeout before the 5 Mbit/s
// final arrived. Above 1 so that the estimate can grow when the link does (by the gain at each
// re-measure), and low enough that the bottleneck's queue grows by at most 1 - 1/gain of a pair.
//
// No libwebsockets and no sockets here: plain arithmetic on samples, unit-tested alone
// (tests/net/LinkEstimatorTest.cpp). Not thread-safe: the lws service thread owns each one.

#include <algorithm>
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
    static constexpr double PACING_GAIN = 1.15;
    // The least pacing rate (2 Mbit/s): an estimate that fell while nothing got through (a network
    // outage) must not leave the socket crawling when the link comes back, since the estimate grows
    // only by PACING_GAIN a re-measure.
    static constexpr double PACING_FLOOR_BYTES_PER_S = 250000;
    // The socket's pacing rate for a measured rate.
    static double pacingRate(double bytesPerSecond) {
        return bytesPerSecond > 0 ? std::max(PACING_GAIN * bytesPerSecond, PACING_FLOOR_BYTES_PER_S) : 0;
    }
    static constexpr std::chrono::seconds SUSTAINED_FOR{2};

    // What the socket reported at one moment.
    struct Sample {
        Clock::time_point at;
        uint64_t bytesAcked = 0;     // TCP_INFO tcpi_bytes_acked: acknowledged since the connection began
        uint64_t queuedBytes = 0;    // SIOCOUTQ: written, not yet acknowledged (in the pipe or queued)
        uint64_t unsentBytes = 0;    // SIOCOUTQNSD: written, not yet sent
        uint32_t rttUs = 0;          // TCP_INFO tcpi_rtt (smoothed); 0: unknown
        uint32_t minRttUs = 0;       // TCP_INFO tcpi_min_rtt; 0: unknown
        uint64_t rwndLimitedUs = 0;  // TCP_INFO tcpi_rwnd_limited: time the reader's window held TCP back
    };

    struct Decision {
        bool write = true;
        std::chrono::microseconds retryIn{0};  // when !write: sample again then
    };

    void observe(const Sample& s);
    // A pair (or reply) of `bytes` was just written; afterWaiting: the gate had held it (mayWrite
    // said no before it said yes), so the link was the limit until now.
    void wrote(std::size_t bytes, bool afterWaiting = false);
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
    // Pair to pair while the link is the limit (see the class comment).
    bool mHaveWrite = false;
    bool mLastWriteWaited = false;
    Clock::time_point mWriteAt{};
    uint64_t mWriteAcked = 0;
    uint64_t mWriteRwndLimitedUs = 0;
    double mSustainedBytes = 0;
    double mSustainedSeconds = 0;
    Clock::time_point mSustainedAt{};
    uint64_t mMaxQueued = 0;
};

}  // namespace slabcast::net
