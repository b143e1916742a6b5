#pragma once
// Names the calling thread (at most 15 characters kept), so that per-thread CPU time in
// /proc/PID/task/*/stat, top -H and perf say which of the server's threads spent it
// (server/scripts/saturation-bench.sh). Threads it starts inherit the name (oneTBB's workers, made
// on a render thread's first render, are counted with it).

#include <string>

#include <pthread.h>

namespace slabcast::session {

inline void nameThisThread(const std::string& name) {
    (void)pthread_setname_np(pthread_self(), name.substr(0, 15).c_str());
}

}  // namespace slabcast::session
