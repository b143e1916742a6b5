#pragma once
// The websocket protocol of one server, without the socket: who is admitted (path, subprotocol,
// origin, token, readiness, ?volume=, the session limit), what each client message does (open, view,
// settings, ping, stats; bad ones get an `error` naming the field), the rate limit of costly
// commands, and the text of `hello` and `stats`. StreamServer keeps only what touches libwebsockets
// (reading headers, joining fragments, writing) and calls this; unit tests drive it with no socket
// and a clock of their own.
//
// Threads: the lws service thread only (or a test's thread); it holds no lock. Each session's state
// is a SessionState owned by the caller. Render work leaves through RenderHooks, so the protocol
// neither knows nor waits for the render service.

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <map>

#include "access/AuditLog.hpp"
#include "net/ServerConfig.hpp"
#include "net/SessionState.hpp"
#include "session/Catalog.hpp"
#include "session/ServerMetrics.hpp"
#include "session/SessionRequest.hpp"
#include "slabcast/proto/FrameHeader.hpp"
#include "slabcast/proto/MessageCodec.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::net {

class SessionProtocol {
  public:
    using Clock = std::chrono::steady_clock;

    // Replies queued for one session beyond this are dropped (and counted in stats'
    // replies_dropped): a client that floods the server with bad messages cannot make it hold an
    // unbounded backlog of error replies.
    static constexpr std::size_t MAX_QUEUED_TEXT = 64;

    // What the protocol asks of the render side (RenderService in the server, a recorder in tests).
    struct RenderHooks {
        // Replaces the session's request; isCommand as RenderService::submit.
        std::function<void(uint64_t session, const session::SessionRequest& request, bool isCommand)> submit;
        // hello's "volumes" (RenderService::volumesJson).
        std::function<nlohmann::json()> volumes;
        // The session's client asked for an h264 keyframe (RenderService::requestKeyframe); may be empty.
        std::function<void(uint64_t session)> keyframe;
    };

    // What a websocket handshake presented, as read from its HTTP headers.
    struct Handshake {
        std::string subprotocol;     // the one the server's table matched (empty: none)
        std::string path;            // the request's path, without the query
        std::string origin;          // Origin (empty: none sent; browsers always send one)
        std::string tokenArgument;   // ?token= (empty: none)
        std::string protocolHeader;  // the whole Sec-WebSocket-Protocol list
        std::string volumeArgument;  // ?volume= (empty: none)
        std::string authorization;   // the Authorization header ("Bearer T"; empty: none)
        std::string socketPeer;      // the socket's peer address
        std::string forwardedFor;    // X-Forwarded-For (read only with --trust-proxy)
    };
    struct Refusal {
        int httpStatus = 0;  // 400, 401, 403, 404 or 503
        std::string reason;  // the HTTP answer's body, and the log's reason
        bool full = false;   // refused at the session limit
    };

    // A whole message as received (fragments joined by the caller, up to max_message_bytes).
    struct Received {
        std::string text;       // empty when binary or too large (not kept)
        bool binary = false;    // a binary frame: not part of the protocol
        bool tooLarge = false;  // over max_message_bytes
        std::size_t bytes = 0;  // its size on the wire
    };

    SessionProtocol(ServerConfig config, const session::Catalog& catalog, session::ServerMetrics& metrics,
                    std::string backendName, RenderHooks render);

    // What admission decided: a refusal, or who the session is.
    struct Admission {
        std::optional<Refusal> refusal;
        std::string identity;  // the token's name; ANONYMOUS on a server without tokens
        std::string session;   // the audit log's id for the session ("<server instance>-<n>")
        std::string peer;      // as the audit line names it
    };
    static constexpr const char* ANONYMOUS = "anonymous";

    // Nothing when the handshake may become a session, else the HTTP answer (counted in the
    // metrics). openSessions: sessions open now; notReadyReason: empty when the server is ready.
    std::optional<Refusal> admit(const Handshake& handshake, int openSessions,
                                 const std::string& notReadyReason);
    // admit, and the connect line in the audit log (when there is one) written before the answer: a
    // handshake that would be admitted is refused 503 when its line cannot be written.
    Admission admitAs(const Handshake& handshake, int openSessions, const std::string& notReadyReason);

    // A session admitted and established: its state made, hello queued.
    void start(SessionState& s, uint64_t id, std::string urlVolume, Clock::time_point now,
               const Admission& admitted = {});
    // A session gone: its close line in the audit log, its identity's session count.
    void closed(const SessionState& s, Clock::time_point now);

    // The audit log written from now on (nullptr: none); not owned.
    void setAuditLog(access::AuditLog* audit) { mAudit = audit; }
    // Replaces the tokens (sessions already admitted keep going).
    void setTokens(access::TokenTable tokens) { mTokens = std::move(tokens); }
    // Re-reads --token-file (SIGHUP): the new tokens, or an error naming the file and line while the
    // old ones stay in force; either way a token_reload line. Returns the number of names.
    proto::Result<std::size_t> reloadTokens();
    // Reopens the audit log at its path (SIGHUP, after a rotation moved it); nothing without one.
    proto::Result<void> reopenAuditLog();
    // Whether /metrics may be answered: always on a server without tokens, else only to an
    // Authorization: Bearer header with one of them.
    bool metricsAuthorized(const std::string& authorizationHeader) const;
    // /readyz's reason from the audit log (empty: fine); when unavailable, first tries its kept lines
    // again, so a log whose disk has room again recovers without a session having to be refused.
    std::string auditUnavailableReason();
    // Sessions by identity (the per-identity counters of /metrics, Prometheus text).
    std::string identityMetricsText() const;

    // Dispatches a whole client message; replies and errors go to s.textOut.
    void receive(SessionState& s, const Received& message, Clock::time_point now);

    // A render or encode failure for the session's current request.
    void renderFailed(SessionState& s, const proto::Error& error) const;
    // The header a pair goes out with: this session's next frame id and the pair's seq.
    proto::FrameHeader frameHeaderFor(SessionState& s, const session::OutgoingPair& pair) const;
    // Counts a pair written (bytes: the whole frame).
    void pairSent(SessionState& s, const proto::FrameHeader& header, std::size_t bytes,
                  Clock::time_point now = Clock::now()) const;
    // Pairs remembered for acks; older ones are forgotten (an ack of one is an error).
    static constexpr std::size_t MAX_UNACKED_PAIRS = 64;
    // h264 pairs written without an ack, from a client that has acked before, after which its
    // interactive pairs go back to jpeg (and a settings message tells it): about a second at 30
    // pairs/s, far more than the one pair in flight that congestion control allows.
    static constexpr uint32_t VIDEO_UNACKED_LIMIT = 30;

    // Queues a reply unless MAX_QUEUED_TEXT are waiting (then it is dropped and counted).
    void queueText(SessionState& s, std::string text) const;
    void queueError(SessionState& s, const proto::Error& error, std::optional<uint32_t> seq) const;

    std::string helloMessage() const;
    std::string statsMessage(const SessionState& s, Clock::time_point now) const;
    // Open messages accepted, by catalogue index (for /metrics).
    const std::vector<uint64_t>& opensByVolume() const { return mOpensByVolume; }

  private:
    void dispatch(SessionState& s, const std::string& text, Clock::time_point now);
    void onOpen(SessionState& s, const proto::ClientMessage& m, std::optional<uint32_t> seq);
    void onView(SessionState& s, const proto::ClientMessage& m, std::optional<uint32_t> seq) const;
    void onSettings(SessionState& s, const proto::ClientMessage& m) const;
    void onPing(SessionState& s, const proto::ClientMessage& m) const;
    // An acknowledgement: the pair of that seq was received (messages.json "ack").
    void onAck(SessionState& s, const proto::ClientMessage& m, Clock::time_point now) const;
    // The session's client stopped acking its h264 frames: jpeg from now on.
    void videoUnacknowledged(SessionState& s) const;
    // The session's settings as a settings message.
    void queueSettings(SessionState& s) const;
    bool takeCommandToken(SessionState& s, Clock::time_point now) const;
    // A view or open message's preset and partial view, within the image size limit; all or nothing.
    proto::Result<void> applyViewChecked(proto::View& view, const proto::ClientMessage& m) const;
    // The token the handshake presented: ?token=, else Authorization: Bearer, else a
    // "slabcast.token.T" subprotocol.
    static std::string presentedToken(const Handshake& handshake);
    // The checks of admit; `identity` is set when the token check passed.
    std::optional<Refusal> check(const Handshake& handshake, int openSessions,
                                 const std::string& notReadyReason, std::string& identity) const;
    // Writes an audit line (true when there is no log); the event's identity, peer and session come
    // from the session.
    bool audit(const SessionState& s, nlohmann::json event) const;

    struct IdentityCounters {
        int64_t sessions = 0;
        uint64_t sessionsTotal = 0;
        uint64_t opensTotal = 0;
    };

    const ServerConfig mConfig;
    const session::Catalog& mCatalog;
    session::ServerMetrics& mMetrics;
    const std::string mBackendName;
    const RenderHooks mRender;
    const std::string mFullReason;  // the 503's text at the session limit
    const std::string mRateLimitedReason;
    std::vector<uint64_t> mOpensByVolume;  // by catalogue index
    access::TokenTable mTokens;
    access::AuditLog* mAudit = nullptr;
    const std::string mInstance;  // random, so that audit session ids differ across restarts
    uint64_t mNextAuditSession = 1;
    std::map<std::string, IdentityCounters> mByIdentity;
};

}  // namespace slabcast::net
