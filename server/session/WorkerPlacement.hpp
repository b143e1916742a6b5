#pragma once
// Which render worker renders which session: the choice when a session opens a volume, the
// assignment, and taking a worker out (failover).
//
// A session is assigned to one worker when it opens a volume: the least-loaded worker (fewest
// sessions) that holds the volume (resident in its renderer, or with sessions on it), unless that
// worker has more than one session over the least-loaded worker of all, which then takes it and
// makes the volume resident too. So sessions of one volume stay together, where they share renders,
// until one worker has more than its share. A worker taken out (its renderer could not be made, or
// its renders kept failing: RenderWorker) has its sessions moved to the other workers, in session
// order, each to the worker the rule above picks then; a session with no worker left is -1.
//
// Not thread-safe: the RenderService holds it under its one mutex, and so does every caller (the
// service thread's submit and removeSession, the render threads' failover and residency). It keeps
// each worker's WorkerMetrics `up` (0 once taken out) and `sessions` current; the metrics belong to
// ServerMetrics.

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include "session/ServerMetrics.hpp"

namespace slabcast::session {

class WorkerPlacement {
  public:
    explicit WorkerPlacement(int workers);
    // The worker's metrics, once ServerMetrics has made them (null: none to keep).
    void setMetrics(int worker, WorkerMetrics* metrics) { at(worker).metrics = metrics; }

    int workers() const { return static_cast<int>(mWorkers.size()); }
    // A worker is up once its renderer is made, until it is taken out.
    void bringUp(int worker);
    bool up(int worker) const;
    int workersUp() const;
    int sessionsOf(int worker) const;
    WorkerMetrics* metricsOf(int worker) const { return at(worker).metrics; }

    // What a worker's renderer holds, which counts as holding the volume when choosing.
    void hold(int worker, int volumeIndex);
    void dropHeld(int worker);

    // The volume `session` has open now (-1: none): its session counts as one of that volume's on
    // its worker. Called whenever the session's request changes.
    void setVolume(uint64_t session, int volumeIndex);
    // The worker for a session opening volumeIndex (-1: none is up); `exclude` is not chosen.
    int choose(int volumeIndex, int exclude) const;
    // Moves the session to `worker` (-1: none), keeping the workers' session counts.
    void assign(uint64_t session, int worker);
    int workerOf(uint64_t session) const;  // -1: none
    void remove(uint64_t session);

    struct Move {
        uint64_t session = 0;
        int to = -1;  // -1: no worker is left
    };
    // Takes the worker out and moves its sessions (in session order); none if it was not up.
    std::optional<std::vector<Move>> takeOut(int worker);

  private:
    struct Worker {
        WorkerMetrics* metrics = nullptr;
        bool up = false;
        int sessions = 0;
        std::set<int> held;  // catalogue indices resident in its renderer
    };
    struct Seat {
        int worker = -1;
        int volumeIndex = -1;
    };
    Worker& at(int worker) { return mWorkers.at(static_cast<std::size_t>(worker)); }
    const Worker& at(int worker) const { return mWorkers.at(static_cast<std::size_t>(worker)); }

    std::vector<Worker> mWorkers;
    std::map<uint64_t, Seat> mSeats;  // by session id: takeOut moves them in that order
};

}  // namespace slabcast::session
