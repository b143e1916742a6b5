#pragma once
// Faults made on purpose, so that the fault tests can drive the real server into the failures a
// reading room meets rarely: a GL context lost under a render worker, an encoder that fails. Off
// unless slabcast-server's environment sets SLABCAST_FAULTS; nothing here is reachable from a client.
//
//   SLABCAST_FAULTS="context_lost=N[@W][xK],encode_failure=N"
//
// context_lost=N@W: worker W's (default 0) N-th render (1-based) and, its context being gone, every
// render after it fails with backend_error "... GL_CONTEXT_LOST" until the worker makes its renderer
// again; xK: the context is lost that way K times in all (default 1), each at the first render
// after the previous remake. encode_failure=N: the N-th encoding of an image (over all workers)
// fails. A spec that does not parse is a start-up error naming the item.
//
// Threads: beforeRender(w) is called by worker w's render thread only, rendererMade(w) by the same
// thread; beforeEncode by any encoder thread. Counters are atomics; the plan is fixed at construction.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "slabcast/proto/Result.hpp"

namespace slabcast::session {

class FaultInjection {
  public:
    static constexpr const char* ENVIRONMENT_VARIABLE = "SLABCAST_FAULTS";

    FaultInjection() = default;  // no faults
    // Parses a spec (see above); the empty string is no faults.
    static proto::Result<std::shared_ptr<FaultInjection>> parse(std::string_view spec);

    bool any() const { return mContextLostAt > 0 || mEncodeFailureAt > 0; }
    // What the spec asked for, for the start-up log.
    std::string describe() const;

    // Render thread of `worker`: the error this render fails with, or none.
    std::optional<proto::Error> beforeRender(int worker);
    // Render thread of `worker`: it has made its renderer again (a lost context is a fresh one).
    void rendererMade(int worker);
    // Encoder threads: the error this encoding fails with, or none.
    std::optional<proto::Error> beforeEncode();

  private:
    int mContextLostWorker = 0;
    uint64_t mContextLostAt = 0;  // 0: never
    int mContextLossesLeft = 0;
    uint64_t mEncodeFailureAt = 0;  // 0: never

    // The lost worker's render thread only.
    uint64_t mRenders = 0;
    bool mLost = false;
    bool mArmedAfterRemake = false;  // a further loss is due at the first render after a remake
    std::atomic<uint64_t> mEncodes{0};
};

// True for a backend failure that means the renderer's context is gone (GL_CONTEXT_LOST,
// EGL_CONTEXT_LOST): only making the renderer again can bring it back.
bool isContextLost(const proto::Error& error);

}  // namespace slabcast::session
