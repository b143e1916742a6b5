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

// A link of `rate` bytes/s kept busy by 30 KB pairs: writes when the gate allows, samples every 5 ms.
void drive(LinkEstimator& link, double rate, std::chrono::milliseconds duration, uint64_t& acked,
           uint64_t& queued, std::chrono::microseconds& t) {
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
    LinkEstimator link;
    uint64_t acked = 0;
    uint64_t queued = 0;
    std::chrono::microseconds t{0};
    link.observe(at(t, 0, 0));
    drive(link, 625000.0, 2000ms, acked, queued, t);  // 5 Mbit/s
    EXPECT_NEAR(link.bytesPerSecond(), 625000.0, 625000.0 * 0.1);
    // The queue never grew beyond about two pairs (one being sent, one allowed behind it).
    EXPECT_LE(link.maxQueuedBytes(), 60000u);
}

TEST(LinkEstimatorTest, AnIdleLinkKeepsItsRate) {
    LinkEstimator link;
    uint64_t acked = 0;
    uint64_t queued = 0;
    std::chrono::microseconds t{0};
    link.observe(at(t, 0, 0));
    drive(link, 250000.0, 1000ms, acked, queued, t);  // 2 Mbit/s
    const double rate = link.bytesPerSecond();
    ASSERT_GT(rate, 0);
    // Let it drain, then a second of nothing to send: samples with nothing queued say nothing.
    acked += queued;
    queued = 0;
    t += 200ms;
    link.observe(at(t, acked, 0));
    for (int i = 0; i < 100; ++i) {
        t += 10ms;
        link.observe(at(t, acked, 0));
    }
    EXPECT_NEAR(link.bytesPerSecond(), rate, rate * 0.15);
    EXPECT_EQ(link.queueDelayMs(), 0);
    EXPECT_TRUE(link.mayWrite().write);
}

TEST(LinkEstimatorTest, AFastLinkThatDrainsBetweenSamplesStaysUnmeasured) {
    // Loopback or a LAN: every pair is acknowledged before the next sample, so the link is never the
    // bottleneck and nothing is fitted to it (a rate from such samples would be the pair rate).
    LinkEstimator link;
    uint64_t acked = 0;
    std::chrono::microseconds t{0};
    link.observe(at(t, 0, 0));
    for (int i = 0; i < 100; ++i) {
        ASSERT_TRUE(link.mayWrite().write);
        link.wrote(30000);
        acked += 30000;
        t += 10ms;
        link.observe(at(t, acked, 0));
    }
    EXPECT_EQ(link.bytesPerSecond(), 0);
    EXPECT_EQ(link.queueDelayMs(), 0);
}

TEST(LinkEstimatorTest, APairAwaitingADelayedAckLeavesTheRateUnmeasured) {
    // A small pair on a fast link, all of it sent (nothing unsent), waits 40 ms for the reader's
    // delayed ACK: the link was never the bottleneck, so its "rate" (the pair over the ACK delay)
    // must not be fitted to.
    LinkEstimator link;
    uint64_t acked = 0;
    std::chrono::microseconds t{0};
    link.observe(at(t, 0, 0));
    for (int i = 0; i < 50; ++i) {
        ASSERT_TRUE(link.mayWrite().write);
        link.wrote(2000);
        for (int k = 1; k <= 8; ++k) {
            t += 5ms;
            Sample s = at(t, acked, k < 8 ? 2000 : 0);
            s.unsentBytes = 0;
            if (k == 8) {
                acked += 2000;
                s.bytesAcked = acked;
            }
            link.observe(s);
        }
    }
    EXPECT_EQ(link.bytesPerSecond(), 0);
}

TEST(LinkEstimatorTest, GateAllowsThePipeAndSlack) {
    LinkEstimator link;
    uint64_t acked = 0;
    uint64_t queued = 0;
    std::chrono::microseconds t{0};
    link.observe(at(t, 0, 0, 20000));
    drive(link, 1e6, 1000ms, acked, queued, t);
    const double rate = link.bytesPerSecond();
    ASSERT_GT(rate, 0.9e6);
    // 20 ms of pipe plus 10 ms of slack at about 1 MB/s: about 30 KB.
    link.observe(at(t + 1ms, acked, 0, 20000));
    EXPECT_NEAR(static_cast<double>(link.allowedQueueBytes()), rate * 0.030, 1000);
    link.observe(at(t + 2ms, acked, 100000, 20000));
    EXPECT_NEAR(link.queueDelayMs(), 100000 / rate * 1000, 1);
    const auto d = link.mayWrite();
    EXPECT_FALSE(d.write);
    EXPECT_EQ(d.retryIn, LinkEstimator::MAX_RETRY);  // 70 ms of excess, clamped
    link.observe(at(t + 3ms, acked, 20000, 20000));
    EXPECT_TRUE(link.mayWrite().write);
}

TEST(LinkEstimatorTest, AStoppedReaderStopsTheWrites) {
    LinkEstimator link;
    uint64_t acked = 0;
    uint64_t queued = 0;
    std::chrono::microseconds t{0};
    link.observe(at(t, 0, 0));
    drive(link, 625000.0, 500ms, acked, queued, t);
    // The reader stops: nothing is acknowledged any more. At most one more pair goes in.
    int writes = 0;
    for (int i = 0; i < 200; ++i) {
        if (link.mayWrite().write) {
            link.wrote(30000);
            queued += 30000;
            ++writes;
        }
        t += 5ms;
        link.observe(at(t, acked, queued));
    }
    EXPECT_LE(writes, 1);
    EXPECT_LE(link.maxQueuedBytes(), 60000u);
}

}  // namespace
}  // namespace slabcast::net
