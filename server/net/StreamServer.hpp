#pragma once
// The network side of slabcast-server, over libwebsockets: the websocket endpoint /stream
// (subprotocol "slabcast"; /stream?volume=ID names the volume for routers) and, on the same port,
// HTTP: static files or a placeholder page at /, /healthz (liveness), /readyz (readiness: 200 once
// the app has called markReady, else 503 with the reason) and /metrics (Prometheus text).
//
// What the protocol says (admission, dispatch, rate limit, hello, stats) is SessionProtocol's; this
// class only reads handshakes, joins fragments and writes.
//
// Threads: one lws service thread runs run(); every lws callback happens there and catches
// everything. It never renders: view commands go to the RenderService, whose render thread fills each
// session's outbox and calls wake() (lws_cancel_service), after which this thread asks lws for a
// WRITEABLE callback and writes the pair there (one lws_write per callback, LWS_PRE headroom).
// requestStop(), markReady() and markNotReady() are the only calls safe from other threads (and
// signal-handling threads).

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "net/ServerConfig.hpp"
#include "net/SessionProtocol.hpp"
#include "session/Catalog.hpp"
#include "session/RenderService.hpp"
#include "session/ServerMetrics.hpp"
#include "slabcast/proto/Result.hpp"

struct lws;
struct lws_context;
struct lws_vhost;

namespace slabcast::net {

struct Connection;

class StreamServer {
  public:
    StreamServer(ServerConfig config, const session::Catalog& catalog, session::RenderService& render,
                 session::ServerMetrics& metrics, std::string backendName);
    ~StreamServer();
    StreamServer(const StreamServer&) = delete;
    StreamServer& operator=(const StreamServer&) = delete;

    static constexpr int CLOSE_TIMEOUT_S = 3;

    // Creates the lws context and binds; returns the port bound (useful with port 0).
    proto::Result<int> listen();
    // Services until requestStop(); then closes every session (close 1001, going away, with the
    // reason), waiting at most CLOSE_TIMEOUT_S for them.
    void run();
    // Any thread; the reason is logged and sent in each session's close frame.
    void requestStop(std::string reason = "stop requested");
    // Wakes the service thread (lws_cancel_service); any thread.
    void wake();
    // Readiness, for /readyz and new sessions (refused with 503 and the reason while not ready). A
    // server starts not ready; the app marks it ready once the render service has started and every
    // catalogue volume is resident, and not ready again when it stops. Any thread.
    void markReady();
    void markNotReady(std::string reason);
    // SIGHUP: the service thread re-reads --token-file (a bad file leaves the old tokens in force,
    // logged with its line number) and reopens the audit log. Any thread.
    void requestReload();
    // The audit log the protocol writes from listen() on (nullptr: none); not owned, outlives this.
    void setAuditLog(access::AuditLog* audit) { mProtocol.setAuditLog(audit); }

    // The lws protocol callback; public only so that the C callback table can reach it.
    int callback(lws* wsi, int reason, void* user, void* in, std::size_t len);

  private:
    int onHttp(lws* wsi, void* user, const char* uri);
    int onHttpWriteable(lws* wsi, void* user);
    int onFilter(lws* wsi, void* user);
    int onEstablished(lws* wsi, void* user);
    int onReceive(Connection& c, const void* in, std::size_t len);
    int onWriteable(Connection& c);
    // Writes the session's ready pair if the link has drained enough (else arms a timer to look
    // again; the pair stays in the outbox, where a newer one replaces it). False: the write failed.
    bool writePairIfLinkAllows(Connection& c, bool& wrote);
    void onTimer(Connection& c);
    // Samples the socket into the session's LinkEstimator and its stats, and tells the render side
    // the link's rate when it changed.
    void sampleLink(Connection& c);
    void onClosed(void* user);
    void onWakeUp();
    void reload();
    // Answers an HTTP request with a small body (and the extra header line, when given).
    int answerHttp(lws* wsi, void* user, unsigned status, const char* type, std::string body,
                   const char* extraName = nullptr, const char* extraValue = nullptr);
    void closeSessions(lws_context* ctx);
    std::string stopReason() const;

    // Asks lws for a WRITEABLE callback when the protocol has queued a reply.
    void wantWriteIfQueued(Connection& c);
    // The empty string when ready, else why not.
    std::string notReadyReason() const;
    // Prometheus lines the service thread knows: sessions and opens by volume, readiness.
    std::string volumeMetricsText() const;
    // Prometheus lines on the sessions' links (LinkEstimator).
    std::string linkMetricsText() const;

    ServerConfig mConfig;
    const session::Catalog& mCatalog;
    session::RenderService& mRender;
    session::ServerMetrics& mMetrics;
    SessionProtocol mProtocol;  // admission, dispatch, rate limit, hello and stats

    std::atomic<lws_context*> mContext{nullptr};
    std::mutex mContextMutex;  // held by wake() while it uses mContext, and by the destructor to clear it
    lws_vhost* mVhost = nullptr;
    std::atomic<bool> mStop{false};
    std::atomic<bool> mReload{false};
    std::map<uint64_t, Connection*> mConnections;  // service thread only
    uint64_t mPairsHeld = 0;                       // service thread only: pairs that waited for a link

    mutable std::mutex mReadinessMutex;
    std::string mNotReadyReason = "starting: the render service has not started yet";
    std::string mStopReason;  // under mReadinessMutex
};

}  // namespace slabcast::net
