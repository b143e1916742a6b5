// WorkerPlacement: sessions of a volume stay on the worker that holds it until it has more than its
// share, down workers are never chosen, the session counts and metrics follow every move, and a
// worker taken out has its sessions moved (or left with none).

#include <gtest/gtest.h>

#include <array>

#include "session/WorkerPlacement.hpp"

namespace slabcast::session {
namespace {

// Three workers up, with metrics.
struct Placement {
    std::array<WorkerMetrics, 3> metrics;
    WorkerPlacement p{3};
    Placement() {
        for (int i = 0; i < 3; ++i) {
            p.setMetrics(i, &metrics[static_cast<std::size_t>(i)]);
            p.bringUp(i);
        }
    }
    // Opens volume `v` for session `id` where choose says.
    int open(uint64_t id, int v) {
        p.setVolume(id, v);
        p.assign(id, -1);
        const int w = p.choose(v, -1);
        p.assign(id, w);
        return w;
    }
};

TEST(WorkerPlacementTest, SessionsOfOneVolumeStayTogetherUntilOneWorkerHasMoreThanItsShare) {
    Placement t;
    EXPECT_EQ(t.open(1, 7), 0);  // all empty: the first least-loaded
    EXPECT_EQ(t.open(2, 7), 0);  // worker 0 holds volume 7 and is one over the least: stays
    EXPECT_EQ(t.open(3, 7), 1);  // worker 0 would be two over: the least-loaded takes it
    EXPECT_EQ(t.open(4, 7), 1);  // the holder with fewest sessions, one over worker 2
    EXPECT_EQ(t.open(5, 7), 2);
    EXPECT_EQ(t.p.sessionsOf(0), 2);
    EXPECT_EQ(t.p.sessionsOf(1), 2);
    EXPECT_EQ(t.p.sessionsOf(2), 1);
    EXPECT_EQ(t.metrics[0].sessions.load(), 2);
    EXPECT_EQ(t.metrics[2].sessions.load(), 1);
}

TEST(WorkerPlacementTest, AVolumeResidentInARendererCountsAsHeld) {
    Placement t;
    t.p.hold(2, 5);
    EXPECT_EQ(t.open(1, 5), 2);  // worker 2 holds it, and is not over the least-loaded
    EXPECT_EQ(t.open(2, 6), 0);  // nobody holds 6: the least-loaded
    t.p.dropHeld(2);
    t.p.remove(1);
    EXPECT_EQ(t.open(3, 5), 1);  // held nowhere now: the least-loaded (worker 0 has one session)
}

TEST(WorkerPlacementTest, DownAndExcludedWorkersAreNotChosen) {
    WorkerPlacement p(3);
    EXPECT_EQ(p.choose(0, -1), -1);  // none up yet
    p.bringUp(1);
    EXPECT_EQ(p.choose(0, -1), 1);
    EXPECT_EQ(p.choose(0, 1), -1);
    p.bringUp(2);
    EXPECT_EQ(p.choose(0, 1), 2);
    EXPECT_EQ(p.workersUp(), 2);
    EXPECT_FALSE(p.up(0));
    EXPECT_FALSE(p.up(-1));
    EXPECT_FALSE(p.up(3));
}

TEST(WorkerPlacementTest, ASessionThatLeavesItsVolumeNoLongerCountsForIt) {
    Placement t;
    t.open(1, 4);  // worker 0
    t.open(2, 9);  // worker 1
    // Session 1 closes its volume but keeps its worker: volume 4 is held by nobody now.
    t.p.setVolume(1, -1);
    EXPECT_EQ(t.p.workerOf(1), 0);
    EXPECT_EQ(t.open(3, 4), 2);  // the least-loaded, not worker 0
    t.p.remove(1);
    EXPECT_EQ(t.p.workerOf(1), -1);
    EXPECT_EQ(t.p.sessionsOf(0), 0);
    EXPECT_EQ(t.metrics[0].sessions.load(), 0);
}

TEST(WorkerPlacementTest, AWorkerTakenOutHasItsSessionsMovedInSessionOrder) {
    Placement t;
    t.open(1, 3);  // 0
    t.open(2, 3);  // 0
    t.open(3, 8);  // 1
    const auto moves = t.p.takeOut(0);
    ASSERT_TRUE(moves);
    ASSERT_EQ(moves->size(), 2u);
    EXPECT_EQ((*moves)[0].session, 1u);
    EXPECT_EQ((*moves)[0].to, 2);  // the least-loaded: nobody else holds volume 3
    EXPECT_EQ((*moves)[1].session, 2u);
    EXPECT_EQ((*moves)[1].to, 2);  // worker 2 holds volume 3 now
    EXPECT_FALSE(t.p.up(0));
    EXPECT_EQ(t.metrics[0].up.load(), 0);
    EXPECT_EQ(t.metrics[0].sessions.load(), 0);
    EXPECT_EQ(t.p.sessionsOf(2), 2);
    EXPECT_FALSE(t.p.takeOut(0));  // already out
}

TEST(WorkerPlacementTest, WithNoWorkerLeftTheMovedSessionsHaveNone) {
    WorkerPlacement p(1);
    p.bringUp(0);
    p.setVolume(1, 0);
    p.assign(1, p.choose(0, -1));
    ASSERT_EQ(p.workerOf(1), 0);
    const auto moves = p.takeOut(0);
    ASSERT_TRUE(moves);
    ASSERT_EQ(moves->size(), 1u);
    EXPECT_EQ(moves->front().to, -1);
    EXPECT_EQ(p.workerOf(1), -1);
    EXPECT_EQ(p.workersUp(), 0);
}

}  // namespace
}  // namespace slabcast::session
