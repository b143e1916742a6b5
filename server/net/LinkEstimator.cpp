#include "net/LinkEstimator.hpp"

#include <algorithm>
#include <cmath>

namespace slabcast::net {

namespace {

// The reader's window held TCP back for more than a quarter of `seconds` (tcpi_rwnd_limited grew
// from `before` to `now`): a reader that is not reading, whose pace says nothing of the link.
bool readerLimited(uint64_t now, uint64_t before, double seconds) {
    return static_cast<double>(now - std::min(now, before)) > 0.25e6 * seconds;
}

}  // namespace

void LinkEstimator::observe(const Sample& s) {
    if (mHave && s.at > mLast.at) {
        const double dt = std::chrono::duration<double>(s.at - mLast.at).count();
        const double acked = s.bytesAcked >= mLast.bytesAcked ? double(s.bytesAcked - mLast.bytesAcked) : 0;
        const bool busyBefore = mLast.queuedBytes + mWrittenSince > 0;
        const bool busyAfter = s.queuedBytes > 0;
        // TCP held bytes back at one end of the interval (the window or the pacing, not the
        // application, limited it): only then do its acknowledgements come at the link's rate.
        const bool heldBack = mLast.unsentBytes > 0 || s.unsentBytes > 0;
        // A reader that is not reading (its window closed) holds TCP back too, but that says nothing
        // of the link: a stalled reader's intervals measured a rate near 0, and the socket paced at
        // that crawled once it read again (StreamServerTest's slow reader under ASan: no final in 60 s).
        const bool stalledReader = readerLimited(s.rwndLimitedUs, mLast.rwndLimitedUs, dt);
        // Busy all along: the interval measures the link. One that drained within it was idle for
        // part of it, and its acknowledgements may have come in a burst, so it says nothing: a fast
        // link that drains every pair between samples is never the bottleneck, and its rate stays
        // unmeasured (nothing is fitted to it). Nor does one whose bytes were all sent and only
        // await their acknowledgement: a small pair on a fast link waits out the reader's delayed
        // ACK (up to 40 ms on Linux), which measured a loopback browser session at 50 KB/s and
        // made the link fit send it JPEG at quality 40.
        if (busyBefore && busyAfter && heldBack && !stalledReader && dt > 0) {
            const double decay = std::exp(-dt / std::chrono::duration<double>(RATE_WINDOW).count());
            mBusyBytes = mBusyBytes * decay + acked;
            mBusySeconds = mBusySeconds * decay + dt;
        }
    }
    mLast = s;
    mHave = true;
    mWrittenSince = 0;
    mMaxQueued = std::max(mMaxQueued, queuedBytes());
}

void LinkEstimator::wrote(std::size_t bytes, bool afterWaiting) {
    const double dt = std::chrono::duration<double>(mLast.at - mWriteAt).count();
    if (afterWaiting && mLastWriteWaited && mHaveWrite && dt > 0 && mLast.bytesAcked >= mWriteAcked &&
        !readerLimited(mLast.rwndLimitedUs, mWriteRwndLimitedUs, dt)) {
        const double decay = std::exp(-dt / std::chrono::duration<double>(RATE_WINDOW).count());
        mSustainedBytes = mSustainedBytes * decay + static_cast<double>(mLast.bytesAcked - mWriteAcked);
        mSustainedSeconds = mSustainedSeconds * decay + dt;
        mSustainedAt = mLast.at;
    }
    mLastWriteWaited = afterWaiting;
    mHaveWrite = mHave;
    mWriteAt = mLast.at;
    mWriteAcked = mLast.bytesAcked;
    mWriteRwndLimitedUs = mLast.rwndLimitedUs;
    mWrittenSince += bytes;
    mLastPairBytes = bytes;
    mMaxQueued = std::max(mMaxQueued, queuedBytes());
}

double LinkEstimator::bytesPerSecond() const {
    // A few ms of samples say little: wait for 20 ms of busy time.
    const double busy = mBusySeconds >= 0.02 ? mBusyBytes / mBusySeconds : 0;
    const bool sustainedNow = mSustainedSeconds >= 0.05 && mLast.at - mSustainedAt < SUSTAINED_FOR;
    return busy > 0 && sustainedNow ? std::min(busy, mSustainedBytes / mSustainedSeconds) : busy;
}

double LinkEstimator::queueDelayMs() const {
    const double rate = bytesPerSecond();
    return rate > 0 ? 1000.0 * static_cast<double>(queuedBytes()) / rate : 0;
}

uint64_t LinkEstimator::allowedQueueBytes() const {
    const double rate = bytesPerSecond();
    if (rate <= 0) {
        return std::max<uint64_t>(MIN_QUEUE_BYTES, mLastPairBytes);
    }
    const double seconds = mLast.minRttUs / 1e6 + std::chrono::duration<double>(QUEUE_SLACK).count();
    return std::max<uint64_t>(MIN_QUEUE_BYTES, static_cast<uint64_t>(rate * seconds));
}

LinkEstimator::Decision LinkEstimator::mayWrite() const {
    const uint64_t queued = queuedBytes();
    const uint64_t allowed = allowedQueueBytes();
    if (!mHave || queued <= allowed) {
        return {true, {}};
    }
    const double rate = bytesPerSecond();
    // Sample again when the excess should have drained (unknown rate: soon).
    double us = rate > 0 ? 1e6 * static_cast<double>(queued - allowed) / rate : 5000;
    us = std::clamp(us, 1000.0, 1000.0 * static_cast<double>(MAX_RETRY.count()));
    return {false, std::chrono::microseconds(static_cast<int64_t>(us))};
}

}  // namespace slabcast::net
