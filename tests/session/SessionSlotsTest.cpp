// SessionSlots without threads: latest wins, one render in flight and one pair in the outbox per
// session, shared renders, the most overdue first, interactive then final, failed loads, failed
// renders and encodings, and sessions moved off a worker. The tests pass `now` to pickJobs, so no
// test waits on time.

#include <gtest/gtest.h>

#include <chrono>
#include <memory>

#include "FakeRendering.hpp"
#include "TestVolumes.hpp"
#include "session/Catalog.hpp"
#include "session/SessionSlots.hpp"

namespace slabcast::session {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::chrono::milliseconds IDLE_FINAL{30};

// One worker (0) up, over a catalogue of a loaded volume (0) and one whose load fails (1).
struct Slots {
    Catalog catalog;
    ServerMetrics metrics;
    QualityLadder ladder = QualityLadder::builtIn();
    std::unique_ptr<VolumeStore> store;
    WorkerPlacement placement{2};
    std::unique_ptr<VolumeCalibrations> calibrations;
    std::unique_ptr<SessionSlots> slots;
    int releases = 0;

    Slots() {
        catalog.add("a", "/data/a", true);
        catalog.add("bad", "/data/bad", true);
        store = std::make_unique<VolumeStore>(
            catalog, 0,
            [](const std::string& source) -> proto::Result<std::shared_ptr<const volume::Volume>> {
                if (source == "/data/bad") {
                    return proto::makeError(proto::ErrorCode::CorruptData, source + ": truncated");
                }
                return std::shared_ptr<const volume::Volume>(
                    testvol::uniformVolume({8, 8, 4}, {1, 1, 1}, 100));
            });
        EXPECT_TRUE(store->loadNow(0));
        EXPECT_FALSE(store->loadNow(1));
        metrics.setWorkerCount(2);
        placement.setMetrics(0, &metrics.worker(0));
        placement.setMetrics(1, &metrics.worker(1));
        placement.bringUp(0);
        calibrations = std::make_unique<VolumeCalibrations>(catalog, ladder, metrics);
        slots = std::make_unique<SessionSlots>(*store, placement, *calibrations, ladder, metrics, IDLE_FINAL);
    }

    static SessionRequest request(int volumeIndex, double level, uint32_t seq, bool interactive = false) {
        SessionRequest r = testing::fakeRequest(volumeIndex, level, seq);
        r.settings.interactiveEncoding = proto::Encoding::Raw;
        r.settings.interactive = interactive;
        return r;
    }
    SessionSlots::Submitted submit(uint64_t id, const SessionRequest& r, bool isCommand) {
        return slots->submit(id, r, isCommand, [this] { ++releases; });
    }
    std::vector<RenderJob> pick(Clock::time_point now = Clock::now()) {
        std::optional<Clock::time_point> wakeAt;
        bool woke = false;
        return slots->pickJobs(0, now, wakeAt, woke);
    }
    // The group's render went well: every job gets a pair of its own encode key.
    static EncodeWork rendered(std::vector<RenderJob> jobs) {
        EncodeWork work;
        work.jobs = std::move(jobs);
        work.images = std::make_shared<const payload::StereoPair>();
        for (const RenderJob& j : work.jobs) {
            auto pair = std::make_shared<EncodedPair>();
            pair->header.encoding = j.encoding;
            work.encoded[j.encodeKey] = std::move(pair);
        }
        return work;
    }
    // Picks, encodes and delivers whatever the worker picks now.
    std::vector<RenderJob> renderOnce(Clock::time_point now = Clock::now()) {
        auto jobs = pick(now);
        EncodeWork work = rendered(jobs);
        (void)slots->beginEncoding(work.jobs, true);
        slots->deliver(work, {});
        return jobs;
    }
};

TEST(SessionSlotsTest, TheLatestRequestWinsAndTheOthersCountAsCoalesced) {
    Slots t;
    const uint64_t s = t.slots->add();
    const auto submitted = t.submit(s, Slots::request(0, 1, 1), true);
    EXPECT_EQ(submitted.wake, 0);
    EXPECT_FALSE(submitted.noWorker);
    t.submit(s, Slots::request(0, 2, 2), true);
    t.submit(s, Slots::request(0, 3, 3), true);
    const auto jobs = t.pick();
    ASSERT_EQ(jobs.size(), 1u);
    EXPECT_EQ(jobs[0].request.seq, 3u);
    EXPECT_EQ(jobs[0].request.view.window.level, 3);
    EXPECT_EQ(jobs[0].quality, PairQuality::Final);
    EXPECT_EQ(t.metrics.pairsCoalesced.load(), 2u);
    EXPECT_EQ(t.metrics.worker(0).queue.load(), 1);  // one session waited for a render
    EXPECT_EQ(t.metrics.worker(0).sessions.load(), 1);
}

TEST(SessionSlotsTest, ANewRequestRendersWhileTheLastIsEncodedButNotWhileTheOutboxIsFull) {
    Slots t;
    const uint64_t s = t.slots->add();
    t.submit(s, Slots::request(0, 1, 1), false);
    auto first = t.pick();
    ASSERT_EQ(first.size(), 1u);
    t.submit(s, Slots::request(0, 2, 2), false);
    EXPECT_TRUE(t.pick().empty());  // its render is in flight
    EncodeWork work = Slots::rendered(first);
    (void)t.slots->beginEncoding(work.jobs, true);
    auto second = t.pick();  // pipelined: the next render while the first is encoded
    ASSERT_EQ(second.size(), 1u);
    EXPECT_EQ(second[0].request.seq, 2u);
    EXPECT_TRUE(t.slots->deliver(work, {}));
    EXPECT_EQ(t.slots->takeReady(), std::vector<uint64_t>{s});
    EncodeWork next = Slots::rendered(second);
    (void)t.slots->beginEncoding(next.jobs, true);
    t.slots->deliver(next, {});  // replaces the untaken first pair
    EXPECT_EQ(t.metrics.pairsReplaced.load(), 1u);
    t.submit(s, Slots::request(0, 3, 3), false);
    EXPECT_TRUE(t.pick().empty());  // the outbox is full: a slow reader costs no renders
    int wake = -1;
    const SessionDelivery d = t.slots->take(s, wake);
    EXPECT_EQ(wake, 0);
    ASSERT_TRUE(d.pair);
    EXPECT_EQ(d.pair->seq, 2u);
    EXPECT_EQ(t.pick().size(), 1u);
}

// An h264 frame the client has not taken is never replaced (the stream's next frame needs it): a
// video session's next frame renders while the last is encoded, as any session's does, and waits
// behind the untaken frame; no job is picked until both are taken.
TEST(SessionSlotsTest, AnUntakenH264FrameIsNotReplacedTheNextWaitsBehindIt) {
    Slots t;
    const uint64_t s = t.slots->add();
    auto video = [](double level, uint32_t seq) {
        SessionRequest r = Slots::request(0, level, seq, true);
        r.settings.interactiveEncoding = proto::Encoding::H264;
        r.view.image.bits = 8;
        return r;
    };
    const auto t0 = Clock::now();  // before every command: each pick is interactive
    t.submit(s, video(1, 1), true);
    const auto first = t.pick(t0);
    ASSERT_EQ(first.size(), 1u);
    ASSERT_TRUE(first[0].video);
    EncodeWork a = Slots::rendered(first);
    (void)t.slots->beginEncoding(a.jobs, true);
    t.submit(s, video(2, 2), true);
    const auto second = t.pick(t0);  // pipelined: rendered while the first frame is encoded
    ASSERT_EQ(second.size(), 1u);
    EXPECT_TRUE(t.slots->deliver(a, {}));
    EncodeWork b = Slots::rendered(second);
    (void)t.slots->beginEncoding(b.jobs, true);
    EXPECT_TRUE(t.slots->deliver(b, {}));
    EXPECT_EQ(t.metrics.pairsReplaced.load(), 0u);
    EXPECT_EQ(t.metrics.videoFramesReplaced.load(), 0u);
    t.submit(s, video(3, 3), true);
    EXPECT_TRUE(t.pick(t0).empty());  // two frames to take: a slow reader costs no renders
    int wake = -1;
    SessionDelivery d = t.slots->take(s, wake);
    ASSERT_TRUE(d.pair);
    EXPECT_EQ(d.pair->seq, 1u);
    EXPECT_TRUE(d.more);
    EXPECT_EQ(wake, -1);
    EXPECT_TRUE(t.pick(t0).empty());
    d = t.slots->take(s, wake);
    ASSERT_TRUE(d.pair);
    EXPECT_EQ(d.pair->seq, 2u);
    EXPECT_FALSE(d.more);
    EXPECT_EQ(wake, 0);
    EXPECT_EQ(t.pick(t0).size(), 1u);
}

// What follows an untaken frame waits behind it where the newest wins, and a failed render replaces
// both (the lost frame makes the stream's next frame an IDR).
TEST(SessionSlotsTest, BehindAnUntakenFrameTheNewestWinsAndAnErrorReplacesBoth) {
    Slots t;
    const uint64_t s = t.slots->add();
    SessionRequest r = Slots::request(0, 1, 1, true);
    r.settings.interactiveEncoding = proto::Encoding::H264;
    r.view.image.bits = 8;
    const auto t0 = Clock::now();
    t.submit(s, r, true);
    const auto frame = t.pick(t0);
    ASSERT_EQ(frame.size(), 1u);
    EncodeWork a = Slots::rendered(frame);
    (void)t.slots->beginEncoding(a.jobs, true);
    t.slots->deliver(a, {});
    // Two more results delivered behind it (as if rendered before the frame reached the outbox).
    for (uint32_t seq : {2u, 3u}) {
        RenderJob j = frame[0];
        j.request.seq = seq;
        EncodeWork w = Slots::rendered({j});
        t.slots->deliver(w, {});
    }
    EXPECT_EQ(t.metrics.pairsReplaced.load(), 1u);  // seq 2, behind the frame
    EXPECT_EQ(t.metrics.videoFramesReplaced.load(), 1u);
    RenderJob failing = frame[0];
    EncodeWork failed;
    failed.jobs = {failing};
    failed.failure = proto::makeError(proto::ErrorCode::BackendError, "lost");
    t.slots->deliver(failed, {});
    EXPECT_EQ(t.metrics.pairsReplaced.load(), 3u);
    int wake = -1;
    const SessionDelivery d = t.slots->take(s, wake);
    EXPECT_FALSE(d.pair);
    EXPECT_TRUE(d.error);
    EXPECT_FALSE(d.more);
}

TEST(SessionSlotsTest, SessionsWantingTheSameRenderShareOneGroupAndTheMostOverdueLeads) {
    Slots t;
    const uint64_t a = t.slots->add();
    const uint64_t b = t.slots->add();
    const uint64_t c = t.slots->add();
    t.submit(b, Slots::request(0, 5, 1), false);  // first to wait
    t.submit(a, Slots::request(0, 7, 1), false);
    t.submit(c, Slots::request(0, 5, 1), false);
    const auto group = t.pick();
    ASSERT_EQ(group.size(), 2u);
    EXPECT_EQ(group[0].sessionId, b);
    EXPECT_EQ(group[1].sessionId, c);
    EXPECT_EQ(group[0].renderKey, group[1].renderKey);
    const auto next = t.pick();
    ASSERT_EQ(next.size(), 1u);
    EXPECT_EQ(next[0].sessionId, a);
}

TEST(SessionSlotsTest, CommandsMakeInteractivePairsAndIdleFinalMakesTheFinal) {
    Slots t;
    const uint64_t s = t.slots->add();
    const auto t0 = Clock::now();
    t.submit(s, Slots::request(0, 1, 1, true), true);
    const auto jobs = t.renderOnce(t0);
    ASSERT_EQ(jobs.size(), 1u);
    EXPECT_EQ(jobs[0].quality, PairQuality::Interactive);
    EXPECT_EQ(jobs[0].effectiveView.image.width, 8);  // the default interactive scale, 2
    int wake = -1;
    ASSERT_TRUE(t.slots->take(s, wake).pair);
    std::optional<Clock::time_point> wakeAt;
    bool woke = false;
    EXPECT_TRUE(t.slots->pickJobs(0, t0, wakeAt, woke).empty());  // the final is owed, not due
    ASSERT_TRUE(wakeAt);
    const auto final = t.slots->pickJobs(0, *wakeAt, wakeAt, woke);
    ASSERT_EQ(final.size(), 1u);
    EXPECT_EQ(final[0].quality, PairQuality::Final);
    EXPECT_EQ(final[0].effectiveView.image.width, 16);
    EXPECT_NE(final[0].encodeKey, jobs[0].encodeKey);
}

// A client that decodes jpeg_ls gets its finals in it while its link measures under 10 Mbit/s
// (SLOW_LINK_BYTES_PER_S); on a faster or unmeasured link, and for a client that did not offer it,
// finals stay in the settings' encoding.
TEST(SessionSlotsTest, ASlowLinkGetsItsFinalsInTheSlowLinkEncodingItOffered) {
    Slots t;
    const uint64_t offers = t.slots->add();
    const uint64_t silent = t.slots->add();
    SessionRequest r = Slots::request(0, 1, 1);
    SessionRequest withLs = r;
    withLs.settings.slowLinkEncoding = proto::Encoding::JpegLs;
    const auto finalEncodingAt = [&](uint64_t id, const SessionRequest& request, double rate) {
        t.slots->setLinkRate(id, rate);
        t.submit(id, request, false);
        const auto jobs = t.renderOnce();
        int wake = -1;
        (void)t.slots->take(id, wake);
        EXPECT_EQ(jobs.size(), 1u);
        return jobs.empty() ? proto::Encoding::Raw : jobs[0].encoding;
    };
    EXPECT_EQ(finalEncodingAt(offers, withLs, 0), r.settings.finalEncoding) << "unmeasured: not slow";
    EXPECT_EQ(finalEncodingAt(offers, withLs, 5e6 / 8), proto::Encoding::JpegLs);
    EXPECT_EQ(finalEncodingAt(offers, withLs, 20e6 / 8), r.settings.finalEncoding);
    EXPECT_EQ(finalEncodingAt(silent, r, 5e6 / 8), r.settings.finalEncoding);
    EXPECT_EQ(t.metrics.finalsForSlowLinks.load(), 1u);
}

TEST(SessionSlotsTest, AVolumeThatFailedToLoadIsTheSessionsErrorOnce) {
    Slots t;
    const uint64_t s = t.slots->add();
    t.submit(s, Slots::request(1, 1, 1), true);  // a view command does not try the load again
    std::optional<Clock::time_point> wakeAt;
    bool woke = false;
    EXPECT_TRUE(t.slots->pickJobs(0, Clock::now(), wakeAt, woke).empty());
    EXPECT_TRUE(woke);
    EXPECT_EQ(t.slots->takeReady(), std::vector<uint64_t>{s});
    int wake = -1;
    const SessionDelivery d = t.slots->take(s, wake);
    ASSERT_TRUE(d.error);
    EXPECT_EQ(d.error->code, proto::ErrorCode::CorruptData);
    woke = false;
    EXPECT_TRUE(t.slots->pickJobs(0, Clock::now(), wakeAt, woke).empty());
    EXPECT_FALSE(woke);  // told once, until the request changes
}

TEST(SessionSlotsTest, AFailedEncodingFailsOnlyTheSessionsOfThatEncoding) {
    Slots t;
    const uint64_t raw = t.slots->add();
    const uint64_t png = t.slots->add();
    t.submit(raw, Slots::request(0, 4, 1), false);
    auto other = Slots::request(0, 4, 1);
    other.settings.finalEncoding = proto::Encoding::Png;
    t.submit(png, other, false);
    EncodeWork work = Slots::rendered(t.pick());
    ASSERT_EQ(work.jobs.size(), 2u);
    const RenderJob& pngJob = work.jobs[0].sessionId == png ? work.jobs[0] : work.jobs[1];
    work.encoded.erase(pngJob.encodeKey);
    const std::map<std::string, proto::Error> failures{
        {pngJob.encodeKey, proto::makeError(proto::ErrorCode::Internal, "png: failed")}};
    (void)t.slots->beginEncoding(work.jobs, true);
    t.slots->deliver(work, failures);
    int wake = -1;
    EXPECT_TRUE(t.slots->take(raw, wake).pair);
    const SessionDelivery d = t.slots->take(png, wake);
    EXPECT_FALSE(d.pair);
    ASSERT_TRUE(d.error);
    EXPECT_EQ(d.error->message, "png: failed");
    EXPECT_TRUE(t.pick().empty());  // not retried until the request changes
}

TEST(SessionSlotsTest, SessionsMovedOffAWorkerAreRenderedAfreshOrToldNoneIsLeft) {
    Slots t;
    t.placement.bringUp(1);
    const uint64_t a = t.slots->add();
    const uint64_t b = t.slots->add();
    t.submit(a, Slots::request(0, 1, 1), false);
    t.submit(b, Slots::request(0, 2, 1), false);
    ASSERT_EQ(t.placement.workerOf(a), 0);
    ASSERT_EQ(t.placement.workerOf(b), 0);  // holds volume 0, one over worker 1
    t.renderOnce();
    t.renderOnce();
    int wake = -1;
    (void)t.slots->take(a, wake);
    (void)t.slots->take(b, wake);
    EXPECT_TRUE(t.pick().empty());  // both rendered
    const auto moves = t.placement.takeOut(0);
    ASSERT_TRUE(moves);
    ASSERT_EQ(moves->size(), 2u);
    const std::vector<WorkerPlacement::Move> withNone{{a, 1}, {b, -1}};
    EXPECT_TRUE(t.slots->movedOff(withNone, 0, "gone"));
    const SessionDelivery told = t.slots->take(b, wake);
    ASSERT_TRUE(told.error);
    EXPECT_NE(told.error->message.find("no render worker is left (worker 0: gone)"), std::string::npos);
    std::optional<Clock::time_point> wakeAt;
    bool woke = false;
    const auto again = t.slots->pickJobs(1, Clock::now(), wakeAt, woke);
    ASSERT_EQ(again.size(), 1u);  // a, rendered afresh on its new worker
    EXPECT_EQ(again[0].sessionId, a);
}

TEST(SessionSlotsTest, ABackendFailureIsTriedOnceOnAnotherWorker) {
    Slots t;
    t.placement.bringUp(1);
    const uint64_t s = t.slots->add();
    t.submit(s, Slots::request(0, 1, 1), false);
    auto jobs = t.pick();
    ASSERT_EQ(jobs.size(), 1u);
    std::vector<int> woken;
    auto kept = t.slots->retryElsewhere(0, jobs, false, false, [&](int w) { woken.push_back(w); });
    EXPECT_TRUE(kept.empty());
    EXPECT_EQ(woken, std::vector<int>{1});
    EXPECT_EQ(t.placement.workerOf(s), 1);
    std::optional<Clock::time_point> wakeAt;
    bool woke = false;
    auto retry = t.slots->pickJobs(1, Clock::now(), wakeAt, woke);
    ASSERT_EQ(retry.size(), 1u);
    // The same version failing again is not moved again: it is the session's error.
    kept = t.slots->retryElsewhere(1, retry, false, false, [&](int w) { woken.push_back(w); });
    EXPECT_EQ(kept.size(), 1u);
    EXPECT_EQ(woken.size(), 1u);
}

TEST(SessionSlotsTest, ARemovedSessionIsForgottenAndWithNoWorkerUpTheSessionIsTold) {
    Slots t;
    const uint64_t s = t.slots->add();
    t.submit(s, Slots::request(0, 1, 1), false);
    t.submit(s, Slots::request(1, 1, 2), false);
    EXPECT_EQ(t.releases, 0);          // no budget: leaving volume 0 evicts nothing
    EXPECT_EQ(t.slots->remove(s), 1);  // the volume it had open
    EXPECT_EQ(t.placement.workerOf(s), -1);
    EXPECT_EQ(t.metrics.worker(0).sessions.load(), 0);
    EXPECT_EQ(t.slots->remove(s), -1);
    (void)t.placement.takeOut(0);
    const uint64_t late = t.slots->add();
    const auto submitted = t.submit(late, Slots::request(0, 1, 1), false);
    EXPECT_TRUE(submitted.noWorker);
    EXPECT_EQ(submitted.wake, -1);
    int wake = -1;
    const SessionDelivery d = t.slots->take(late, wake);
    ASSERT_TRUE(d.error);
    EXPECT_EQ(d.error->code, proto::ErrorCode::BackendError);
}

}  // namespace
}  // namespace slabcast::session
