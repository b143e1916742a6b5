#pragma once
// How a client waits before reopening a lost connection: messages.json's endpoint reconnect_first_ms
// (250 ms), doubling to reconnect_max_ms (8 s), and back to the first once a connection succeeds.
// slabcast-view and slabcast-load share it through client/connection's WebSocketConnection; the
// browser client (client/web/js/connection.js) reads the same two numbers. Plain value; one thread.

#include <algorithm>
#include <chrono>

#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::proto {

class ReconnectBackoff {
  public:
    static inline const std::chrono::milliseconds FIRST{endpoint().reconnectFirstMs};
    static inline const std::chrono::milliseconds MAX{endpoint().reconnectMaxMs};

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
