// RenderService on fake renderers: latest wins and coalescing, replaced pairs, fairness, failing
// renders, sessions across workers, workers taken out. Every wait is bounded and waits on the
// service's wake-ups or the fake's log, never on time.

#include <gtest/gtest.h>

#include <algorithm>

#include "FakeRendering.hpp"
#include "session/FaultInjection.hpp"

namespace slabcast::testing {
namespace {

using session::FaultInjection;
using session::RenderService;

TEST(RenderServiceTest, LatestWinsAndCommandsCoalesce) {
    ServiceHarness h(1, {{"a", false}});
    ASSERT_TRUE(h.start());
    const uint64_t s = h.service->addSession();
    h.log.setGate(false);
    h.service->submit(s, ServiceHarness::request(0, 0, 0), false);
    ASSERT_TRUE(h.log.waitFor([&] { return h.log.started == 1; }));
    // While the first render is held back, 50 view commands arrive: only the last is rendered next.
    for (uint32_t seq = 1; seq <= 50; ++seq) {
        h.service->submit(s, ServiceHarness::request(0, seq, seq), true);
    }
    h.log.setGate(true);
    const auto got = h.until(s, 50);
    ASSERT_FALSE(got.empty());
    ASSERT_TRUE(got.back().pair);
    EXPECT_EQ(got.back().pair->seq, 50u);
    EXPECT_EQ(ServiceHarness::levelOf(*got.back().pair), 50);
    EXPECT_EQ(h.log.rendersOf([](const FakeRender&) { return true; }), 2);  // the first, then the latest
    EXPECT_EQ(h.metrics.pairsCoalesced.load(), 49u);
}

TEST(RenderServiceTest, AnUntakenPairIsReplacedByTheNewer) {
    ServiceHarness h(1, {{"a", false}});
    ASSERT_TRUE(h.start());
    // A pair is replaced when the session's next render finishes before the client took the last: the
    // next render can start while the last pair is being encoded (pipelining), so a JPEG encoding of a
    // large image gives it time. Whether it starts in that window is up to the threads: try a few
    // sessions, and check what take returns whichever way each went.
    int replacedRuns = 0;
    for (int attempt = 0; attempt < 10 && replacedRuns == 0; ++attempt) {
        const uint64_t s = h.service->addSession();
        const uint64_t replacedBefore = h.metrics.pairsReplaced.load();
        const int startedBefore = h.log.started;
        // Levels new to every attempt: a state sent before would come from the cache of encoded pairs.
        auto first = ServiceHarness::request(0, 10 + 2 * attempt, 1);
        first.view.image.width = first.view.image.height = 1024;
        first.settings.finalEncoding = proto::Encoding::Jpeg;
        auto second = first;
        second.view.window.level = 11 + 2 * attempt;
        second.seq = 2;
        uint64_t wakesBefore = 0;
        {
            std::lock_guard lock(h.wakeMutex);
            wakesBefore = h.wakes;
        }
        h.log.setGate(false);
        h.service->submit(s, first, false);
        ASSERT_TRUE(h.log.waitFor([&] { return h.log.started == startedBefore + 1; }))
            << "attempt " << attempt << ": " << h.log.started << " started, " << startedBefore << " before";
        h.service->submit(s, second, false);
        h.log.setGate(true);
        // Not taking: wait until the second render ran, or the first pair blocks it (one-pair outbox).
        const bool secondRan =
            h.log.waitFor([&] { return h.log.renders.size() >= static_cast<std::size_t>(startedBefore + 2); },
                          std::chrono::milliseconds(2000));
        if (secondRan) {
            // Both pairs delivered (one wake-up each), the client having taken neither: the outbox
            // holds the second only.
            std::unique_lock lock(h.wakeMutex);
            ASSERT_TRUE(
                h.woken.wait_for(lock, std::chrono::seconds(10), [&] { return h.wakes >= wakesBefore + 2; }));
            lock.unlock();
            auto d = h.service->take(s);
            ASSERT_TRUE(d.pair);
            EXPECT_EQ(d.pair->seq, 2u);
            EXPECT_EQ(h.metrics.pairsReplaced.load(), replacedBefore + 1);
            replacedRuns++;
        } else {
            auto got = h.until(s, 2);
            ASSERT_FALSE(got.empty());
            ASSERT_TRUE(got.back().pair);
            EXPECT_EQ(got.back().pair->seq, 2u);
        }
        h.service->removeSession(s);
    }
    EXPECT_GT(replacedRuns, 0) << "in 10 tries the next render never finished before the last pair was taken";
}

TEST(RenderServiceTest, SessionsTakeTurns) {
    ServiceHarness h(1, {{"a", false}});
    h.log.cost = std::chrono::microseconds(300);
    ASSERT_TRUE(h.start());
    constexpr int SESSIONS = 3, TOTAL = 90;
    std::vector<uint64_t> ids;
    std::vector<uint32_t> seqs(SESSIONS, 0);
    std::vector<int> pairs(SESSIONS, 0);
    for (int i = 0; i < SESSIONS; ++i) {
        ids.push_back(h.service->addSession());
        h.service->submit(ids.back(), ServiceHarness::request(0, i * 100, 0), false);
    }
    // Every session always wants more: each pair taken is answered at once with a new view, so a
    // worker that favoured one session (the first, say) would starve the others.
    int total = 0;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (total < TOTAL && std::chrono::steady_clock::now() < deadline) {
        uint64_t seen = 0;
        {
            std::lock_guard lock(h.wakeMutex);
            seen = h.wakes;
        }
        bool any = false;
        for (int i = 0; i < SESSIONS; ++i) {
            auto d = h.service->take(ids[static_cast<std::size_t>(i)]);
            ASSERT_FALSE(d.error);
            if (d.pair) {
                any = true;
                total++;
                pairs[static_cast<std::size_t>(i)]++;
                const uint32_t seq = ++seqs[static_cast<std::size_t>(i)];
                h.service->submit(ids[static_cast<std::size_t>(i)],
                                  ServiceHarness::request(0, i * 100 + seq % 50, seq), true);
            }
        }
        if (!any) {
            std::unique_lock lock(h.wakeMutex);
            h.woken.wait_until(lock, deadline, [&] { return h.wakes != seen; });
        }
    }
    ASSERT_GE(total, TOTAL);
    // Taking turns leaves the counts within a pair or two of each other; but this thread answers
    // the sessions one after another, and when a loaded machine (ctest -j2, sanitizers) delays it
    // by more than a render, the worker rightly serves the sessions that have answered while one has
    // not. Such a delay was seen to leave a spread of 3 in one run of three. A worker that favoured a
    // session would leave a spread of tens (a favoured session takes nearly all 90), which the
    // bound of 6 still catches.
    const auto [lo, hi] = std::minmax_element(pairs.begin(), pairs.end());
    EXPECT_LE(*hi - *lo, 6) << "pairs per session: " << pairs[0] << ", " << pairs[1] << ", " << pairs[2];
}

TEST(RenderServiceTest, AFailingRenderIsNotRetriedForever) {
    ServiceHarness h(1, {{"a", false}});
    h.log.fail = [](int, const proto::View& v) -> std::optional<proto::Error> {
        if (v.window.level == 666) {
            return proto::makeError(proto::ErrorCode::TooLarge, "fake: this view is too much");
        }
        return std::nullopt;
    };
    ASSERT_TRUE(h.start());
    const uint64_t bad = h.service->addSession();
    const uint64_t good = h.service->addSession();
    h.service->submit(bad, ServiceHarness::request(0, 666, 1), false);
    ASSERT_TRUE(h.nextError(bad, proto::ErrorCode::TooLarge));
    // The worker goes on: another session is served, and its renders are the only ones after.
    for (uint32_t seq = 1; seq <= 5; ++seq) {
        h.service->submit(good, ServiceHarness::request(0, seq, seq), false);
        auto g = h.next(good);
        ASSERT_TRUE(g && g->pair);
    }
    EXPECT_EQ(h.log.rendersOf([](const FakeRender& r) { return r.level == 666; }), 1);
    // A new request of the failed session is rendered.
    h.service->submit(bad, ServiceHarness::request(0, 7, 2), true);
    auto d = h.next(bad);
    ASSERT_TRUE(d && d->pair);
    EXPECT_EQ(d->pair->seq, 2u);
    EXPECT_EQ(h.service->workersUp(), 1);  // a bad request does not take the worker out
}

TEST(RenderServiceTest, SessionsOnDifferentVolumesSpreadAcrossWorkers) {
    ServiceHarness h(2, {{"a", false}, {"b", false}});
    ASSERT_TRUE(h.start());
    const uint64_t s1 = h.service->addSession();
    const uint64_t s2 = h.service->addSession();
    h.service->submit(s1, ServiceHarness::request(0, 1, 1), false);
    h.service->submit(s2, ServiceHarness::request(1, 2, 1), false);
    EXPECT_NE(h.service->workerOf(s1), h.service->workerOf(s2));
    auto d1 = h.next(s1);
    auto d2 = h.next(s2);
    ASSERT_TRUE(d1 && d1->pair && d2 && d2->pair);
    EXPECT_EQ(ServiceHarness::levelOf(*d1->pair), 1);
    EXPECT_EQ(ServiceHarness::levelOf(*d2->pair), 2);
    EXPECT_EQ(h.log.rendersOf([&](const FakeRender& r) { return r.worker == h.service->workerOf(s1); }), 1);
    EXPECT_EQ(h.log.rendersOf([&](const FakeRender& r) { return r.worker == h.service->workerOf(s2); }), 1);
    EXPECT_EQ(h.metrics.worker(0).renders.load(), 1u);
    EXPECT_EQ(h.metrics.worker(1).renders.load(), 1u);
    EXPECT_EQ(h.metrics.worker(0).sessions.load(), 1);
    EXPECT_EQ(h.metrics.worker(1).sessions.load(), 1);
}

TEST(RenderServiceTest, SessionsAtTheSameViewShareOneRender) {
    ServiceHarness h(2, {{"a", false}, {"b", false}});
    ASSERT_TRUE(h.start());
    // Both workers busy, held at the gate: one on a, two sessions on b; then three sessions come to
    // the same view of a, and all three wait for the worker that holds a.
    h.log.setGate(false);
    const uint64_t blocker = h.service->addSession();
    h.service->submit(blocker, ServiceHarness::request(0, 1, 1), false);
    for (int i = 0; i < 2; ++i) {
        const uint64_t other = h.service->addSession();
        h.service->submit(other, ServiceHarness::request(1, 5 + i, 1), false);
    }
    ASSERT_TRUE(h.log.waitFor([&] { return h.log.started == 2; }));
    std::vector<uint64_t> ids;
    for (int i = 0; i < 3; ++i) {
        ids.push_back(h.service->addSession());
        h.service->submit(ids.back(), ServiceHarness::request(0, 42, 1), false);
        EXPECT_EQ(h.service->workerOf(ids.back()), h.service->workerOf(blocker));
    }
    h.log.setGate(true);
    for (uint64_t id : ids) {
        auto d = h.next(id);
        ASSERT_TRUE(d && d->pair);
        EXPECT_EQ(ServiceHarness::levelOf(*d->pair), 42);
    }
    EXPECT_EQ(h.log.rendersOf([](const FakeRender& r) { return r.level == 42; }), 1);
    EXPECT_EQ(h.metrics.renderShares.load(), 2u);
}

TEST(RenderServiceTest, ManySessionsOfOneVolumeUseEveryWorker) {
    ServiceHarness h(2, {{"a", false}});
    ASSERT_TRUE(h.start());
    std::vector<uint64_t> ids;
    for (int i = 0; i < 4; ++i) {
        ids.push_back(h.service->addSession());
        h.service->submit(ids.back(), ServiceHarness::request(0, i, 1), false);
    }
    EXPECT_EQ(h.metrics.worker(0).sessions.load(), 2);
    EXPECT_EQ(h.metrics.worker(1).sessions.load(), 2);
    for (int i = 0; i < 4; ++i) {
        auto d = h.next(ids[static_cast<std::size_t>(i)]);
        ASSERT_TRUE(d && d->pair);
        EXPECT_EQ(ServiceHarness::levelOf(*d->pair), i);
    }
}

TEST(RenderServiceTest, AWorkerThatCannotStartIsLeftOut) {
    ServiceHarness h(2, {{"a", false}, {"b", false}});
    h.log.failMake = [](int worker) -> std::optional<proto::Error> {
        if (worker == 0) {
            return proto::makeError(proto::ErrorCode::BackendError, "fake: no device 0");
        }
        return std::nullopt;
    };
    auto started = h.start();
    ASSERT_TRUE(started) << started.error().message;
    EXPECT_EQ(started.value(), "fake 1");
    EXPECT_EQ(h.service->workersUp(), 1);
    EXPECT_EQ(h.metrics.worker(0).up.load(), 0);
    const uint64_t s1 = h.service->addSession();
    const uint64_t s2 = h.service->addSession();
    h.service->submit(s1, ServiceHarness::request(0, 1, 1), false);
    h.service->submit(s2, ServiceHarness::request(1, 2, 1), false);
    EXPECT_EQ(h.service->workerOf(s1), 1);
    EXPECT_EQ(h.service->workerOf(s2), 1);
    ASSERT_TRUE(h.next(s1)->pair);
    ASSERT_TRUE(h.next(s2)->pair);
}

TEST(RenderServiceTest, NoWorkerAtAllIsAStartError) {
    ServiceHarness h(2, {{"a", false}});
    h.log.failMake = [](int worker) -> std::optional<proto::Error> {
        return proto::makeError(proto::ErrorCode::BackendError, "fake: no device " + std::to_string(worker));
    };
    auto started = h.start();
    ASSERT_FALSE(started);
    EXPECT_NE(started.error().message.find("no device 0"), std::string::npos) << started.error().message;
    EXPECT_NE(started.error().message.find("no device 1"), std::string::npos) << started.error().message;
}

TEST(RenderServiceTest, AFailingWorkerIsTakenOutAndItsSessionsMove) {
    ServiceHarness h(2, {{"a", false}, {"b", false}});
    // Worker 0's device is gone: every render there fails with backend_error.
    h.log.fail = [](int worker, const proto::View&) -> std::optional<proto::Error> {
        if (worker == 0) {
            return proto::makeError(proto::ErrorCode::BackendError, "fake: context lost");
        }
        return std::nullopt;
    };
    ASSERT_TRUE(h.start());
    const uint64_t s = h.service->addSession();
    h.service->submit(s, ServiceHarness::request(0, 1, 1), false);
    // The failed render is tried on worker 1: the client gets its pair and no error.
    ASSERT_TRUE(h.nextPair(s, 1));
    EXPECT_EQ(h.log.rendersOf([](const FakeRender& r) { return r.worker == 0 && r.level == 1; }), 1);
    EXPECT_EQ(h.service->workerOf(s), 1);
    // Two more sessions land on worker 0 (now the least loaded) and fail there: the third failure in a
    // row takes it out, and every session ends up served by worker 1.
    std::vector<uint64_t> more;
    for (int i = 0; i < 2; ++i) {
        more.push_back(h.service->addSession());
        h.service->submit(more.back(), ServiceHarness::request(1, 10 + i, 1), false);
        ASSERT_TRUE(h.nextPair(more.back(), 10 + i));
    }
    EXPECT_EQ(h.service->workersUp(), 1);
    EXPECT_EQ(h.metrics.worker(0).up.load(), 0);
    EXPECT_EQ(h.metrics.worker(0).failures.load(), 3u);
    const uint64_t late = h.service->addSession();
    h.service->submit(late, ServiceHarness::request(0, 30, 1), false);
    EXPECT_EQ(h.service->workerOf(late), 1);
    ASSERT_TRUE(h.next(late)->pair);
}

TEST(RenderServiceTest, WithNoWorkerLeftTheClientIsTold) {
    ServiceHarness h(1, {{"a", false}});
    h.log.fail = [](int, const proto::View&) -> std::optional<proto::Error> {
        return proto::makeError(proto::ErrorCode::BackendError, "fake: context lost");
    };
    ASSERT_TRUE(h.start());
    const uint64_t s = h.service->addSession();
    for (uint32_t seq = 1; seq <= RenderService::MAX_CONSECUTIVE_FAILURES; ++seq) {
        h.service->submit(s, ServiceHarness::request(0, seq, seq), false);
        auto d = h.next(s);
        ASSERT_TRUE(d && d->error);
        EXPECT_EQ(d->error->code, proto::ErrorCode::BackendError);
    }
    EXPECT_EQ(h.service->workersUp(), 0);
    h.service->submit(s, ServiceHarness::request(0, 9, 9), true);
    auto d = h.next(s);
    ASSERT_TRUE(d && d->error);
    EXPECT_NE(d->error->message.find("no render worker is left"), std::string::npos) << d->error->message;
    EXPECT_EQ(h.log.rendersOf([](const FakeRender&) { return true; }),
              RenderService::MAX_CONSECUTIVE_FAILURES);
}

TEST(RenderServiceTest, ALostContextIsMadeAgainAndTheSessionGetsItsPair) {
    ServiceHarness h(1, {{"a", false}});
    // The context is lost at the first render of level 1; the renderer made after it is fine.
    bool lost = false;
    h.log.fail = [&lost](int, const proto::View& view) -> std::optional<proto::Error> {
        if (view.window.level == 1 && !lost) {
            lost = true;
            return proto::makeError(proto::ErrorCode::BackendError, "fake: glReadPixels: GL_CONTEXT_LOST");
        }
        return std::nullopt;
    };
    ASSERT_TRUE(h.start());
    const uint64_t s = h.service->addSession();
    h.service->submit(s, ServiceHarness::request(0, 1, 1), false);
    const auto p = h.nextPair(s, 1);
    ASSERT_TRUE(p);
    EXPECT_EQ(p->seq, 1u);
    {
        std::lock_guard lock(h.log.mutex);
        EXPECT_EQ(h.log.made[0], 2) << "made at start, and again after the loss";
    }
    EXPECT_EQ(h.service->workersUp(), 1);
    EXPECT_EQ(h.metrics.worker(0).failures.load(), 1u);
    h.service->submit(s, ServiceHarness::request(0, 2, 2), false);
    EXPECT_TRUE(h.nextPair(s, 2));
}

TEST(RenderServiceTest, AFailedEncodingFailsOnlyTheSessionsThatWantedIt) {
    session::RenderServiceOptions options;
    auto faults = FaultInjection::parse("encode_failure=2");  // the blocker's pair is the first
    ASSERT_TRUE(faults.hasValue());
    options.faults = faults.value();
    ServiceHarness h(1, {{"a", false}}, options);
    ASSERT_TRUE(h.start());
    // One render held at the gate, then two sessions at one view, one raw and one png: they share
    // the next render, and only one of their encodings fails.
    h.log.setGate(false);
    const uint64_t blocker = h.service->addSession();
    h.service->submit(blocker, ServiceHarness::request(0, 1, 1), false);
    ASSERT_TRUE(h.log.waitFor([&] { return h.log.started == 1; }));
    const uint64_t raw = h.service->addSession();
    const uint64_t png = h.service->addSession();
    h.service->submit(raw, ServiceHarness::request(0, 42, 7), false);
    auto request = ServiceHarness::request(0, 42, 8);
    request.settings.finalEncoding = proto::Encoding::Png;
    h.service->submit(png, request, false);
    h.log.setGate(true);
    auto first = h.next(blocker);
    ASSERT_TRUE(first && first->pair);
    auto a = h.next(raw);
    auto b = h.next(png);
    ASSERT_TRUE(a && b);
    EXPECT_EQ(h.log.rendersOf([](const FakeRender& r) { return r.level == 42; }), 1) << "one shared render";
    EXPECT_EQ(static_cast<int>(a->error.has_value()) + static_cast<int>(b->error.has_value()), 1)
        << "one encoding failed, the other session got its pair";
    const auto& failed = a->error ? a : b;
    const auto& served = a->error ? b : a;
    EXPECT_NE(failed->error->message.find("encoder failed"), std::string::npos) << failed->error->message;
    ASSERT_TRUE(served->pair);
    if (served->pair->pair->header.encoding == proto::Encoding::Raw) {
        EXPECT_EQ(ServiceHarness::levelOf(*served->pair), 42);
    } else {
        EXPECT_EQ(served->pair->pair->header.encoding, proto::Encoding::Png);
        EXPECT_EQ(served->pair->seq, 8u);
    }
}

// Idle calibration: after each final pair the idle worker renders the view once more at the most
// accurate step of a kind measured fewer than three times (built-in ladder: s1p2 plane step only,
// then s2p1 scale only, then s2p2 both, three times each), and then renders nothing more.
TEST(RenderServiceTest, AnIdleWorkerMeasuresEachKindOfStepThreeTimes) {
    ServiceHarness h(1, {{"a", false}}, {}, {}, true);
    ASSERT_TRUE(h.start());
    const uint64_t s = h.service->addSession();
    std::size_t expected = 0;
    for (uint32_t seq = 1; seq <= 11; ++seq) {
        h.service->submit(s, ServiceHarness::request(0, 40 + seq, seq), true);
        const auto got = h.until(s, seq);
        ASSERT_FALSE(got.empty());
        ASSERT_TRUE(got.back().pair);
        // The final, and after the first nine finals the calibration render of the view.
        expected += seq <= 9 ? 2 : 1;
        ASSERT_TRUE(h.log.waitFor([&] { return h.log.renders.size() >= expected; }))
            << "final " << seq << ": " << h.log.renders.size() << " renders";
        EXPECT_EQ(h.log.renders.back().level, 40 + seq) << "the calibration renders the final's view";
    }
    // A tenth calibration would have run before the eleventh final.
    EXPECT_EQ(h.log.renders.size(), 20u);
    EXPECT_EQ(h.metrics.idleCalibrations.load(), 9u);
}

}  // namespace
}  // namespace slabcast::testing
