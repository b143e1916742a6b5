#pragma once
// One libwebsockets client context: no listening socket, one protocol table and one callback
// (src/ClientContext.cpp) for every websocket and HTTP connection made in it. The clients' only way
// into libwebsockets: slabcast-view, slabcast-load and the integration tests' client all connect
// through it (WebSocketConnection, fetchHttp), so the connect, the subprotocol, the token and the
// reconnection live in one place.
//
// Threads: one thread services the context (service(), or a ServiceThread), and every connection
// and timer of the context is used on that thread only (or while no thread services it, e.g. before
// the ServiceThread starts). post() and wake() are the exceptions: any thread may call them, and
// they are built on lws_cancel_service(), the only lws call that is safe from another thread.
// The owner of the context keeps it alive until the connections and timers made in it are gone.

#include <chrono>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>

#include "slabcast/proto/Result.hpp"

struct lws_context;

namespace slabcast::connection {

class ClientContext {
  public:
    struct Options {
        bool tls = false;  // initialise TLS (for wss://)
        // The buffer lws reads a socket into (0: lws's default, 4 KiB): a bigger one reads a large
        // pair in fewer calls.
        std::size_t serviceBufferBytes = 0;
    };

    static proto::Result<std::unique_ptr<ClientContext>> create(const Options& options);
    ~ClientContext();
    ClientContext(const ClientContext&) = delete;
    ClientContext& operator=(const ClientContext&) = delete;

    // Services the context once: waits for a socket, a timer or a wake, and runs what is due; it
    // returns soon after a timer ran. Less than 0: the context cannot be serviced any more.
    int service();
    // Runs `task` on the servicing thread at its next wake (any thread). Tasks still waiting when the
    // context is destroyed are dropped.
    void post(std::function<void()> task);
    // Makes a blocked service() return (any thread).
    void wake();

    // libwebsockets' log: errors only, to `sink` (nullptr: lws's own, stderr). Any thread, before
    // contexts are made.
    using LogSink = void (*)(int level, const char* line);
    static void logErrorsOnly(LogSink sink = nullptr);

    // For the library's own files (timers, connections).
    lws_context* raw() const { return mContext; }
    void runPosted();  // the service thread, from the callback

  private:
    ClientContext() = default;

    lws_context* mContext = nullptr;
    std::mutex mMutex;
    std::deque<std::function<void()>> mPosted;
};

}  // namespace slabcast::connection
