#include "session/WorkerPlacement.hpp"

#include <algorithm>

namespace slabcast::session {

WorkerPlacement::WorkerPlacement(int workers) : mWorkers(static_cast<std::size_t>(std::max(0, workers))) {}

void WorkerPlacement::bringUp(int worker) {
    at(worker).up = true;
}

bool WorkerPlacement::up(int worker) const {
    return worker >= 0 && worker < workers() && at(worker).up;
}

int WorkerPlacement::workersUp() const {
    int n = 0;
    for (const Worker& w : mWorkers) {
        n += w.up ? 1 : 0;
    }
    return n;
}

int WorkerPlacement::sessionsOf(int worker) const {
    return at(worker).sessions;
}

void WorkerPlacement::hold(int worker, int volumeIndex) {
    at(worker).held.insert(volumeIndex);
}

void WorkerPlacement::dropHeld(int worker) {
    at(worker).held.clear();
}

void WorkerPlacement::setVolume(uint64_t session, int volumeIndex) {
    mSeats[session].volumeIndex = volumeIndex;
}

int WorkerPlacement::choose(int volumeIndex, int exclude) const {
    std::vector<int> sessionsOfVolume(mWorkers.size(), 0);
    for (const auto& [id, seat] : mSeats) {
        if (seat.worker >= 0 && seat.volumeIndex == volumeIndex) {
            sessionsOfVolume[static_cast<std::size_t>(seat.worker)]++;
        }
    }
    int least = -1, holder = -1;
    for (int i = 0; i < workers(); ++i) {
        const Worker& w = at(i);
        if (!w.up || i == exclude) {
            continue;
        }
        if (least < 0 || w.sessions < at(least).sessions) {
            least = i;
        }
        const bool holds = w.held.count(volumeIndex) || sessionsOfVolume[static_cast<std::size_t>(i)] > 0;
        if (holds && (holder < 0 || w.sessions < at(holder).sessions)) {
            holder = i;
        }
    }
    if (holder >= 0 && at(holder).sessions <= at(least).sessions + 1) {
        return holder;
    }
    return least;
}

void WorkerPlacement::assign(uint64_t session, int worker) {
    Seat& seat = mSeats[session];
    if (seat.worker >= 0) {
        Worker& old = at(seat.worker);
        old.sessions--;
        if (old.metrics) {
            old.metrics->sessions = old.sessions;
        }
    }
    seat.worker = worker;
    if (worker >= 0) {
        Worker& w = at(worker);
        w.sessions++;
        if (w.metrics) {
            w.metrics->sessions = w.sessions;
        }
    }
}

int WorkerPlacement::workerOf(uint64_t session) const {
    const auto it = mSeats.find(session);
    return it == mSeats.end() ? -1 : it->second.worker;
}

void WorkerPlacement::remove(uint64_t session) {
    if (mSeats.count(session)) {
        assign(session, -1);
        mSeats.erase(session);
    }
}

std::optional<std::vector<WorkerPlacement::Move>> WorkerPlacement::takeOut(int worker) {
    Worker& out = at(worker);
    if (!out.up) {
        return std::nullopt;
    }
    out.up = false;
    if (out.metrics) {
        out.metrics->up = 0;
    }
    std::vector<Move> moves;
    for (auto& [id, seat] : mSeats) {
        if (seat.worker != worker) {
            continue;
        }
        const int to = choose(seat.volumeIndex, worker);
        assign(id, to);
        moves.push_back({id, to});
    }
    return moves;
}

}  // namespace slabcast::session
