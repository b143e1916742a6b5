#pragma once
// How a client waits before reopening a lost connection: 250 ms, doubling to 8 s, and back to 250 ms
// once a connection succeeds. slabcast-view and slabcast-load share it through client/connection's
// WebSocketConnection; the browser client (client/web/js/connection.js) uses the same numbers. Plain
// value; one thread.

#include <algorithm>
#include <chrono>

namespace slabcast::proto {

class ReconnectBackoff {
  public:
    static constexpr std::chrono::milliseconds FIRST{250};
    static constexpr std::chrono::milliseconds MAX{8000};

    // The wait before the next attempt; the one after it is twice as long (at most MAX).
    std::chrono::milliseconds next() {
        const auto wait = mCurrent;
        mCurrent = std::min(mCurrent * 2, MAX);
        return wait;
    }
    // After a connection succeeded.
    void reset() { mCurrent = FIRST; }
    // The wait the next attempt will have.
    std::chrono::milliseconds current() const { return mCurrent; }

  private:
    std::chrono::milliseconds mCurrent = FIRST;
};

}  // namespace slabcast::proto
