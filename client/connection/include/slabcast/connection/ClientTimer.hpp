#pragma once
// A one-shot timer of a ClientContext: its function runs on the context's service thread when the
// delay has passed. start() again replaces the pending run; cancel() drops it.
//
// Threads: the context's service thread only (or while nothing services the context). The timer must
// be destroyed before its context.

#include <chrono>
#include <functional>
#include <memory>

namespace slabcast::connection {

class ClientContext;

class ClientTimer {
  public:
    explicit ClientTimer(ClientContext& context);
    ~ClientTimer();
    ClientTimer(const ClientTimer&) = delete;
    ClientTimer& operator=(const ClientTimer&) = delete;

    // A delay of 0 or less runs it at the next service, not from inside start().
    void start(std::chrono::microseconds delay, std::function<void()> run);
    void cancel();

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;  // lws's list node, which lws hands back to the callback
    std::function<void()> mRun;
};

}  // namespace slabcast::connection
