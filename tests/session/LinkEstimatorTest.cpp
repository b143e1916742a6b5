// LinkEstimator from synthetic socket samples: the rate measured over busy time only, an idle link
// that does not lower it, the write gate (the pipe plus QUEUE_SLACK; one pair before the rate is
// known) and the retry time it asks for.

#include <gtest/gtest.h>

#include <chrono>

#include "net/LinkEstimator.hpp"

namespace slabcast::net {
namespace {

using namespace std::chrono_literals;
using Sample = LinkEstimator::Sample;

const LinkEstimator::Clock::time_point T0{};

Sample at(std::chrono::microseconds t, uint64_t acked, uint64_t queued, uint32_t minRttUs = 0) {
    Sample s;
    s.at = T0 + t;
    s.bytesAcked = acked;
    s.queuedBytes = queued;
    s.unsentBytes = queued;
    s.minRttUs = minRttUs;
    s.rttUs = minRttUs;
    return s;
}

// A socket under a LinkEstimator: what it has acknowledged and still holds, and the time, from a
// first sample of an empty link (with minRttUs as its minimum RTT).
struct SimLink {
    LinkEstimator link;
    uint64_t acked = 0;
    uint64_t queued = 0;
    std::chrono::microseconds t{0};

    explicit SimLink(uint32_t minRttUs = 0) { link.observe(at(t, 0, 0, minRttUs)); }

    // A link of `rate` bytes/s kept busy by 30 KB pairs: writes when the gate allows, samples every
    // 5 ms.
    void drive(double rate, std::chrono::milliseconds duration) {
        const auto end = t + duration;
        while (t < end) {
            if (link.mayWrite().write) {
                link.wrote(30000);
                queued += 30000;
            }
            t += 5ms;
            const auto delivered = static_cast<uint64_t>(rate * 0.005);
            const uint64_t d = std::min(delivered, queued);
            queued -= d;
            acked += d;
            link.observe(at(t, acked, queued));
        }
    }

    // One pair of `bytes`, written when the gate allows, then `samples` samples `every` apart: all of
    // it sent at once and queued unacknowledged until the last, which acknowledges it.
    void writeUntilAcked(uint64_t bytes, int samples, std::chrono::milliseconds every) {
        ASSERT_TRUE(link.mayWrite().write);
        link.wrote(bytes);
        for (int k = 1; k <= samples; ++k) {
            t += every;
            const bool ackedNow = k == samples;
            acked += ackedNow ? bytes : 0;
            Sample s = at(t, acked, ackedNow ? 0 : bytes);
            s.unsentBytes = 0;
            link.observe(s);
        }
    }
};

TEST(LinkEstimatorTest, UnknownRateAllowsOnePairQueued) {
    LinkEstimator link;
    EXPECT_TRUE(link.mayWrite().write);  // nothing sampled yet
    link.observe(at(0us, 0, 0));
    EXPECT_TRUE(link.mayWrite().write);
    link.wrote(30000);
    EXPECT_EQ(link.queuedBytes(), 30000u);
    // One pair queued and the rate unknown: the next pair waits until it is (nearly) gone.
    EXPECT_EQ(link.allowedQueueBytes(), 30000u);
    link.observe(at(1ms, 0, 30001));
    const auto d = link.mayWrite();
    EXPECT_FALSE(d.write);
    EXPECT_GE(d.retryIn, 1ms);
    EXPECT_LE(d.retryIn, LinkEstimator::MAX_RETRY);
    EXPECT_EQ(link.bytesPerSecond(), 0);
}

TEST(LinkEstimatorTest, MeasuresABusyLinksRate) {
    SimLink s;
    s.drive(625000.0, 2000ms);  // 5 Mbit/s
    EXPECT_NEAR(s.link.bytesPerSecond(), 625000.0, 625000.0 * 0.1);
    // The queue never grew beyond about two pairs (one being sent, one allowed behind it).
    EXPECT_LE(s.link.maxQueuedBytes(), 60000u);
}

TEST(LinkEstimatorTest, AnIdleLinkKeepsItsRate) {
    SimLink s;
    s.drive(250000.0, 1000ms);  // 2 Mbit/s
    const double rate = s.link.bytesPerSecond();
    ASSERT_GT(rate, 0);
    // Let it drain, then a second of nothing to send: samples with nothing queued say nothing.
    s.acked += s.queued;
    s.queued = 0;
    s.t += 200ms;
    s.link.observe(at(s.t, s.acked, 0));
    for (int i = 0; i < 100; ++i) {
        s.t += 10ms;
        s.link.observe(at(s.t, s.acked, 0));
    }
    EXPECT_NEAR(s.link.bytesPerSecond(), rate, rate * 0.15);
    EXPECT_EQ(s.link.queueDelayMs(), 0);
    EXPECT_TRUE(s.link.mayWrite().write);
}

TEST(LinkEstimatorTest, AFastLinkThatDrainsBetweenSamplesStaysUnmeasured) {
    // Loopback or a LAN: every pair is acknowledged before the next sample, so the link is never the
    // bottleneck and nothing is fitted to it (a rate from such samples would be the pair rate).
    SimLink s;
    for (int i = 0; i < 100; ++i) {
        s.writeUntilAcked(30000, 1, 10ms);
    }
    EXPECT_EQ(s.link.bytesPerSecond(), 0);
    EXPECT_EQ(s.link.queueDelayMs(), 0);
}

TEST(LinkEstimatorTest, APairAwaitingADelayedAckLeavesTheRateUnmeasured) {
    // A small pair on a fast link, all of it sent (nothing unsent), waits 40 ms for the reader's
    // delayed ACK: the link was never the bottleneck, so its "rate" (the pair over the ACK delay)
    // must not be fitted to.
    SimLink s;
    for (int i = 0; i < 50; ++i) {
        s.writeUntilAcked(2000, 8, 5ms);
    }
    EXPECT_EQ(s.link.bytesPerSecond(), 0);
}

TEST(LinkEstimatorTest, GateAllowsThePipeAndSlack) {
    SimLink s(20000);
    s.drive(1e6, 1000ms);
    const double rate = s.link.bytesPerSecond();
    ASSERT_GT(rate, 0.9e6);
    // 20 ms of pipe plus 10 ms of slack at about 1 MB/s: about 30 KB.
    s.link.observe(at(s.t + 1ms, s.acked, 0, 20000));
    EXPECT_NEAR(static_cast<double>(s.link.allowedQueueBytes()), rate * 0.030, 1000);
    s.link.observe(at(s.t + 2ms, s.acked, 100000, 20000));
    EXPECT_NEAR(s.link.queueDelayMs(), 100000 / rate * 1000, 1);
    const auto d = s.link.mayWrite();
    EXPECT_FALSE(d.write);
    EXPECT_EQ(d.retryIn, LinkEstimator::MAX_RETRY);  // 70 ms of excess, clamped
    s.link.observe(at(s.t + 3ms, s.acked, 20000, 20000));
    EXPECT_TRUE(s.link.mayWrite().write);
}

// A bottleneck with a token bucket (tbf rate 5 Mbit/s, burst 16 KB) and a sender that offers a
// 20 KB pair every 33 ms, more than the link carries: samples every 1 ms. Busy intervals see the
// bursts and over-read it; the pairs written after the gate held them measure the sustained rate.
struct BucketLink {
    LinkEstimator link;
    double rate, tokens, burst;
    uint64_t acked = 0, queued = 0;
    std::chrono::microseconds t{0};
    bool held = false;
    BucketLink(double bytesPerSecond, double burstBytes)
        : rate(bytesPerSecond), tokens(burstBytes), burst(burstBytes) {
        link.observe(at(t, 0, 0));
    }
    void run(std::chrono::milliseconds duration, uint64_t pairBytes, std::chrono::milliseconds every) {
        const auto end = t + duration;
        auto nextPair = t;
        bool ready = false;
        while (t < end) {
            if (t >= nextPair) {
                ready = true;  // latest wins: a newer pair replaces one not yet written
                nextPair += every;
            }
            if (ready) {
                if (link.mayWrite().write) {
                    link.wrote(pairBytes, held);
                    queued += pairBytes;
                    ready = held = false;
                } else {
                    held = true;
                }
            }
            t += 1ms;
            tokens = std::min(burst, tokens + rate * 0.001);
            const auto d = static_cast<uint64_t>(std::min<double>(tokens, static_cast<double>(queued)));
            tokens -= static_cast<double>(d);
            queued -= d;
            acked += d;
            link.observe(at(t, acked, queued));
        }
    }
};

TEST(LinkEstimatorTest, PairsHeldByTheLinkMeasureATokenBucketsSustainedRate) {
    constexpr double RATE = 625000.0;  // 5 Mbit/s, burst 16 KB
    // Pairs of 19 KB every 33 ms mostly pass: each one's first 16 KB goes at once, and the busy
    // intervals alone read the bucket far above its rate.
    BucketLink bursty(RATE, 16384);
    bursty.run(400ms, 19000, 33ms);
    EXPECT_GT(bursty.link.bytesPerSecond(), 1.5 * RATE) << "the over-read this guards against";
    // A link held busy first (30 KB pairs: the gate holds them) measures the sustained rate from pair
    // to pair, which then caps the bursts' reading.
    BucketLink b(RATE, 16384);
    b.run(1000ms, 30000, 33ms);
    EXPECT_NEAR(b.link.bytesPerSecond(), RATE, 0.05 * RATE);
    b.run(1500ms, 19000, 33ms);  // three RATE_WINDOWs: the bursts would be all the busy rate knows
    EXPECT_NEAR(b.link.bytesPerSecond(), RATE, 0.05 * RATE);
    // SUSTAINED_FOR later with nothing held, the busy rate stands alone again (the pairs then grow
    // until one is held and measures anew).
    b.run(1000ms, 19000, 33ms);
    EXPECT_GT(b.link.bytesPerSecond(), 1.5 * RATE);
}

// A reader that stops reading closes its window: TCP is held back, nothing is acknowledged, but that
// is the reader's pace, not the link's. Its intervals (tcpi_rwnd_limited growing) measure nothing,
// so the rate stays where the link put it (before, it fell to near 0, and the socket paced at that
// crawled once the reader read again).
TEST(LinkEstimatorTest, AStalledReaderDoesNotLowerTheRate) {
    SimLink s;
    s.drive(625000.0, 1000ms);
    const double rate = s.link.bytesPerSecond();
    ASSERT_NEAR(rate, 625000.0, 62500.0);
    uint64_t rwndLimited = 0;
    for (int i = 0; i < 300; ++i) {  // 3 s of a closed window, a pair held now and then
        s.t += 10ms;
        rwndLimited += 10000;
        Sample sample = at(s.t, s.acked, s.queued + 60000);
        sample.rwndLimitedUs = rwndLimited;
        s.link.observe(sample);
        if (i % 10 == 0) {
            s.link.wrote(0, true);
        }
    }
    EXPECT_NEAR(s.link.bytesPerSecond(), rate, 0.05 * rate);
    EXPECT_GE(LinkEstimator::pacingRate(1000.0), LinkEstimator::PACING_FLOOR_BYTES_PER_S)
        << "a rate that fell anyway leaves the socket no slower than the floor";
    EXPECT_EQ(LinkEstimator::pacingRate(0), 0) << "unmeasured: no cap";
}

TEST(LinkEstimatorTest, AStoppedReaderStopsTheWrites) {
    SimLink s;
    s.drive(625000.0, 500ms);
    // The reader stops: nothing is acknowledged any more. At most one more pair goes in.
    int writes = 0;
    for (int i = 0; i < 200; ++i) {
        if (s.link.mayWrite().write) {
            s.link.wrote(30000);
            s.queued += 30000;
            ++writes;
        }
        s.t += 5ms;
        s.link.observe(at(s.t, s.acked, s.queued));
    }
    EXPECT_LE(writes, 1);
    EXPECT_LE(s.link.maxQueuedBytes(), 60000u);
}

}  // namespace
}  // namespace slabcast::net
