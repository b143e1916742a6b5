#pragma once
// Services a ClientContext on a thread of its own, for a client that lives beside a GUI or a test
// (slabcast-view's StreamClient, the integration tests' TestClient): the owner's thread hands work
// over with ClientContext::post(), and the connection's handlers run on this thread.
//
// Threads: start() and stop() from the owning thread (never from the service thread itself); the
// context must outlive the ServiceThread. The destructor stops and joins.

#include <atomic>
#include <thread>

namespace slabcast::connection {

class ClientContext;

class ServiceThread {
  public:
    explicit ServiceThread(ClientContext& context) : mContext(context) {}
    ~ServiceThread();
    ServiceThread(const ServiceThread&) = delete;
    ServiceThread& operator=(const ServiceThread&) = delete;

    void start();
    // Returns once the thread has left the context: then the context, its connections and timers
    // may be used (and destroyed) by the caller.
    void stop();

  private:
    ClientContext& mContext;
    std::atomic<bool> mStop{false};
    std::thread mThread;
};

}  // namespace slabcast::connection
