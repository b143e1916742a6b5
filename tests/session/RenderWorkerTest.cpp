// RenderWorker on its own, over real slots and placement and a fake renderer (FakeRendering.hpp):
// it renders what its sessions ask and fills their outboxes, a renderer it cannot make is a start
// error, a lost context makes the renderer again and the session still gets its pair, and failing
// renders take it out. Every wait is bounded and waits on the worker's wake-ups or the fake's log.

#include <gtest/gtest.h>

#include "FakeRendering.hpp"
#include "session/RenderWorker.hpp"

namespace slabcast::testing {
namespace {

using session::RenderWorker;
using session::SessionDelivery;

// A catalogue of one volume, made before the store that is sized by it.
struct OneVolume {
    session::Catalog catalog;
    OneVolume() { catalog.add("a", "/data/a", false); }
};

// One or two workers' surroundings, as the RenderService makes them.
struct WorkerRig : OneVolume {
    session::ServerMetrics metrics;
    session::QualityLadder ladder = session::QualityLadder::builtIn();
    session::VolumeStore store{
        catalog, 0, [](const std::string&) {
            return proto::Result<std::shared_ptr<const volume::Volume>>(
                std::shared_ptr<const volume::Volume>(testvol::uniformVolume({8, 8, 4}, {1, 1, 1}, 100)));
        }};
    session::WorkerPlacement placement{2};
    session::VolumeCalibrations calibrations{catalog, ladder, metrics};
    session::SessionSlots slots{store,  placement, calibrations,
                                ladder, metrics,   std::chrono::milliseconds(30)};
    session::EncodedPairCache cache;
    FakeLog log;
    session::RendererMaker makeRenderer = fakeRendererMaker(log);
    std::mutex mutex;
    bool running = true;
    std::mutex warnMutex;
    std::vector<std::string> warnings;
    std::function<void(const std::string&)> warn = [this](const std::string& w) {
        std::lock_guard lock(warnMutex);
        warnings.push_back(w);
    };
    std::mutex wakeMutex;
    std::condition_variable woken;
    uint64_t wakes = 0;
    std::function<void()> wake = [this] {
        {
            std::lock_guard lock(wakeMutex);
            wakes++;
        }
        woken.notify_all();
    };
    std::vector<std::unique_ptr<RenderWorker>> workers;
    RenderWorker::Context context{
        .mutex = mutex,
        .running = running,
        .slots = slots,
        .placement = placement,
        .calibrations = calibrations,
        .ladder = ladder,
        .store = store,
        .cache = cache,
        .metrics = metrics,
        .makeRenderer = makeRenderer,
        .faults = nullptr,
        .idleCalibration = false,
        .warn = warn,
        .wake = wake,
        .notifyRenderers =
            [this] {
                for (auto& w : workers) {
                    w->wakeRenderer();
                }
            },
        .notifyWorkers =
            [this] {
                for (auto& w : workers) {
                    w->notifyAll();
                }
            },
        .wakeRenderer = [this](int i) { workers.at(static_cast<std::size_t>(i))->wakeRenderer(); }};

    explicit WorkerRig(int n = 1) {
        EXPECT_TRUE(store.loadNow(0));
        metrics.setWorkerCount(static_cast<std::size_t>(n));
        for (int i = 0; i < n; ++i) {
            placement.setMetrics(i, &metrics.worker(static_cast<std::size_t>(i)));
            workers.push_back(std::make_unique<RenderWorker>(i, context));
        }
    }
    ~WorkerRig() {
        {
            std::lock_guard lock(mutex);
            running = false;
        }
        for (auto& w : workers) {
            w->notifyAll();
        }
        for (auto& w : workers) {
            w->join();
        }
    }
    bool startAll() {
        for (auto& w : workers) {
            if (!w->start({})) {
                return false;
            }
        }
        return true;
    }
    uint64_t open(double level, uint32_t seq) {
        std::lock_guard lock(mutex);
        const uint64_t id = slots.add();
        submit(id, level, seq);
        return id;
    }
    // Under the mutex.
    void submit(uint64_t id, double level, uint32_t seq) {
        const auto s = slots.submit(id, ServiceHarness::request(0, level, seq), false, [] {});
        if (s.wake >= 0) {
            workers.at(static_cast<std::size_t>(s.wake))->wakeRenderer();
        }
    }
    // The session's next delivery, waiting (bounded) for the workers' wake-ups.
    std::optional<SessionDelivery> next(uint64_t id) {
        const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        std::unique_lock lock(wakeMutex);
        while (true) {
            const uint64_t seen = wakes;
            lock.unlock();
            SessionDelivery d;
            {
                std::lock_guard slotsLock(mutex);
                int worker = -1;
                d = slots.take(id, worker);
                if (worker >= 0) {
                    workers.at(static_cast<std::size_t>(worker))->wakeRenderer();
                }
            }
            lock.lock();
            if (d.pair || d.error) {
                return d;
            }
            if (!woken.wait_until(lock, until, [&] { return wakes != seen; })) {
                return std::nullopt;
            }
        }
    }
};

TEST(RenderWorkerTest, ItRendersWhatItsSessionAsksAndFillsTheOutbox) {
    WorkerRig rig;
    ASSERT_TRUE(rig.startAll());
    {
        std::lock_guard lock(rig.mutex);
        EXPECT_TRUE(rig.placement.up(0));
    }
    EXPECT_EQ(rig.metrics.worker(0).up.load(), 1);
    const uint64_t s = rig.open(42, 7);
    auto d = rig.next(s);
    ASSERT_TRUE(d && d->pair) << (d && d->error ? d->error->message : "nothing");
    EXPECT_EQ(d->pair->seq, 7u);
    EXPECT_EQ(ServiceHarness::levelOf(*d->pair), 42);
    EXPECT_TRUE(d->pair->pair->header.flags & proto::FRAME_FINAL);
    EXPECT_EQ(rig.metrics.worker(0).renders.load(), 1u);
    EXPECT_GT(rig.metrics.worker(0).residentBytes.load(), 0u);
    EXPECT_EQ(rig.cache.entries(), 1u);
    {
        std::lock_guard lock(rig.mutex);
        rig.submit(s, 43, 8);
    }
    d = rig.next(s);
    ASSERT_TRUE(d && d->pair);
    EXPECT_EQ(ServiceHarness::levelOf(*d->pair), 43);
}

TEST(RenderWorkerTest, ARendererThatCannotBeMadeIsAStartError) {
    WorkerRig rig;
    rig.log.failMake = [](int) -> std::optional<proto::Error> {
        return proto::makeError(proto::ErrorCode::BackendError, "fake: no device");
    };
    const auto started = rig.workers[0]->start({});
    ASSERT_FALSE(started);
    EXPECT_EQ(started.error().message, "fake: no device");
    std::lock_guard lock(rig.mutex);
    EXPECT_FALSE(rig.placement.up(0));
}

TEST(RenderWorkerTest, ALostContextMakesTheRendererAgainAndTheSessionGetsItsPair) {
    WorkerRig rig;
    bool lost = false;
    rig.log.fail = [&lost](int, const proto::View&) -> std::optional<proto::Error> {
        if (!lost) {
            lost = true;
            return proto::makeError(proto::ErrorCode::BackendError, "fake: glFinish: GL_CONTEXT_LOST");
        }
        return std::nullopt;
    };
    ASSERT_TRUE(rig.startAll());
    const uint64_t s = rig.open(9, 1);
    const auto d = rig.next(s);
    ASSERT_TRUE(d && d->pair) << (d && d->error ? d->error->message : "nothing");
    EXPECT_EQ(ServiceHarness::levelOf(*d->pair), 9);
    {
        std::lock_guard lock(rig.log.mutex);
        EXPECT_EQ(rig.log.made[0], 2) << "made at start, and again after the loss";
    }
    EXPECT_EQ(rig.metrics.worker(0).failures.load(), 1u);
    std::lock_guard lock(rig.warnMutex);
    ASSERT_EQ(rig.warnings.size(), 1u);
    EXPECT_NE(rig.warnings[0].find("making its renderer again"), std::string::npos);
}

TEST(RenderWorkerTest, FailingRendersAreTriedOnAnotherWorkerAndTakeTheWorkerOut) {
    WorkerRig rig(2);
    rig.log.fail = [](int worker, const proto::View&) -> std::optional<proto::Error> {
        if (worker == 0) {
            return proto::makeError(proto::ErrorCode::BackendError, "fake: device 0 is bad");
        }
        return std::nullopt;
    };
    ASSERT_TRUE(rig.startAll());
    // Each new session lands on worker 0 (it holds the volume with fewer sessions than worker 1),
    // fails there, and is moved to worker 1, where it gets its pair: no client sees an error.
    std::vector<uint64_t> sessions;
    for (int i = 0; i < RenderWorker::MAX_CONSECUTIVE_FAILURES; ++i) {
        sessions.push_back(rig.open(10 + i, 1));
        const auto d = rig.next(sessions.back());
        ASSERT_TRUE(d && d->pair) << (d && d->error ? d->error->message : "nothing");
        EXPECT_EQ(ServiceHarness::levelOf(*d->pair), 10 + i);
    }
    EXPECT_EQ(rig.log.rendersOf([](const FakeRender& r) { return r.worker == 0; }),
              RenderWorker::MAX_CONSECUTIVE_FAILURES);
    EXPECT_EQ(rig.log.rendersOf([](const FakeRender& r) { return r.worker == 1; }),
              RenderWorker::MAX_CONSECUTIVE_FAILURES);
    // The third failure in a row took worker 0 out (before worker 1 could pick the moved session).
    {
        std::lock_guard lock(rig.mutex);
        EXPECT_FALSE(rig.placement.up(0));
        EXPECT_EQ(rig.placement.workersUp(), 1);
        for (uint64_t s : sessions) {
            EXPECT_EQ(rig.placement.workerOf(s), 1);
        }
    }
    EXPECT_EQ(rig.metrics.worker(0).up.load(), 0);
    EXPECT_EQ(rig.metrics.worker(0).failures.load(),
              static_cast<uint64_t>(RenderWorker::MAX_CONSECUTIVE_FAILURES));
    {
        std::lock_guard lock(rig.warnMutex);
        ASSERT_EQ(rig.warnings.size(), 1u);
        EXPECT_NE(rig.warnings[0].find("render worker 0 taken out: 3 renders in a row failed"),
                  std::string::npos)
            << rig.warnings[0];
    }
    // A new session goes to the worker left.
    const uint64_t late = rig.open(50, 1);
    const auto d = rig.next(late);
    ASSERT_TRUE(d && d->pair);
    EXPECT_EQ(ServiceHarness::levelOf(*d->pair), 50);
    EXPECT_EQ(rig.log.rendersOf([](const FakeRender& r) { return r.worker == 0; }),
              RenderWorker::MAX_CONSECUTIVE_FAILURES);
}

}  // namespace
}  // namespace slabcast::testing
