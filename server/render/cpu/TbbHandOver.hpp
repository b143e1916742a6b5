#pragma once
// oneTBB (Debian's, not built with ThreadSanitizer) hands a parallel_for's tasks to its worker threads
// and joins them through its own atomics, which TSan cannot see; without these marks it reports the
// caller's data (the view, the images) as raced by the workers that read it, and the caller's later
// writes (freeing the view) as racing with them. They tell TSan the order oneTBB guarantees: what the
// caller did before the loop happens before every task, and every task happens before the loop
// returns. Outside a TSan build they compile to nothing. Any thread.
#if defined(__SANITIZE_THREAD__)
#include <sanitizer/tsan_interface.h>
#endif

namespace slabcast::render::cpu {

// The publishing side of a hand-over: the caller before the loop, each task at its end.
inline void tbbHandOut(void* token) {
#if defined(__SANITIZE_THREAD__)
    __tsan_release(token);
#else
    (void)token;
#endif
}

// The receiving side: each task at its start, the caller after the loop.
inline void tbbTakeOver(void* token) {
#if defined(__SANITIZE_THREAD__)
    __tsan_acquire(token);
#else
    (void)token;
#endif
}

}  // namespace slabcast::render::cpu
