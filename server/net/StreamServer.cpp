#include "net/StreamServer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>

#include <libwebsockets.h>
#include <spdlog/spdlog.h>

#include "net/Connection.hpp"
#include "net/SocketProbe.hpp"
#include "net/StaticFiles.hpp"
#include "slabcast/proto/FrameHeader.hpp"
#include "slabcast/proto/MetricNames.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::net {

using proto::ErrorCode;
using proto::makeError;

namespace {

// lws allocates (zeroed) and frees it; what admission decided is kept here from the handshake's
// FILTER callback to ESTABLISHED, as plain characters so that a handshake that never establishes
// leaves nothing to free.
struct WsData {
    Connection* connection;
    char identity[access::TokenTable::MAX_NAME_LENGTH + 1];
    char auditSession[40];
    char peer[72];
};

template <std::size_t N>
void copyInto(char (&to)[N], const std::string& from) {
    const std::size_t n = std::min(from.size(), N - 1);
    std::memcpy(to, from.data(), n);
    to[n] = '\0';
}

// While a session's socket has bytes queued, it is sampled this often (µs).
constexpr int64_t LINK_SAMPLE_US = 10000;

struct HttpData {
    std::string* body;
};

int trampoline(lws* wsi, lws_callback_reasons reason, void* user, void* in, size_t len) {
    auto* server = static_cast<StreamServer*>(lws_context_user(lws_get_context(wsi)));
    if (!server) {
        return lws_callback_http_dummy(wsi, reason, user, in, len);
    }
    return server->callback(wsi, static_cast<int>(reason), user, in, len);
}

// The most one send() of a session is given. lws's default (tx_packet_size 0) is the protocol's
// 4 KiB rx buffer: a 260 KB zstd_delta pair then went out in 64 sends, each after a poll() of its
// own, with the rest copied into lws's buffer first, which cost the service thread more than half
// as much CPU as the encoder (server/app-server/README.md, "The server's own cost"). With this, a
// pair goes to the kernel in one send; what the socket does not take lws keeps and sends when it can.
constexpr std::size_t TX_PACKET_BYTES = std::size_t{1} << 24;

const lws_protocols PROTOCOLS[] = {
    {"http", trampoline, sizeof(HttpData), 0, 0, nullptr, 0},
    {"slabcast", trampoline, sizeof(WsData), 4096, 1, nullptr, TX_PACKET_BYTES},
    {nullptr, nullptr, 0, 0, 0, nullptr, 0},
};

const char PLACEHOLDER_PAGE[] =
    "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>slabcast</title></head>\n"
    "<body><h1>slabcast-server</h1><p>The browser client is not installed here (start the server with "
    "--web-root DIR to serve one). The websocket endpoint is <code>/stream</code> (subprotocol "
    "<code>slabcast</code>); see <a href=\"/metrics\">/metrics</a> and <a href=\"/healthz\">/healthz</a>."
    "</p></body></html>\n";

std::string header(lws* wsi, lws_token_indexes token) {
    const int n = lws_hdr_total_length(wsi, token);
    if (n <= 0 || n > 8192) {
        return {};
    }
    std::string s(static_cast<std::size_t>(n) + 1, '\0');
    if (lws_hdr_copy(wsi, s.data(), n + 1, token) < 0) {
        return {};
    }
    s.resize(static_cast<std::size_t>(n));
    return s;
}

// The value of ?name=... in the handshake's URL (lws decodes it), or "" when absent.
std::string urlArgument(lws* wsi, const std::string& name) {
    char value[512];
    const std::string prefix = name + "=";
    const char* v = lws_get_urlarg_by_name(wsi, prefix.c_str(), value, sizeof value);
    return v ? std::string(v) : std::string();
}

}  // namespace

StreamServer::StreamServer(ServerConfig config, const session::Catalog& catalog,
                           session::RenderService& render, session::ServerMetrics& metrics,
                           std::string backendName)
    : mConfig(std::move(config)),
      mCatalog(catalog),
      mRender(render),
      mMetrics(metrics),
      mProtocol(
          mConfig, catalog, metrics, std::move(backendName),
          SessionProtocol::RenderHooks{[this](uint64_t id, const session::SessionRequest& request,
                                              bool isCommand) { mRender.submit(id, request, isCommand); },
                                       [this] { return mRender.volumesJson(); },
                                       [this](uint64_t id) { mRender.requestKeyframe(id); }}) {}

StreamServer::~StreamServer() {
    lws_context* ctx = nullptr;
    {
        // Under the lock that wake() holds while it uses the context: once cleared, no wake() is
        // still inside lws_cancel_service on it, and a later one does nothing.
        std::lock_guard lock(mContextMutex);
        ctx = mContext.exchange(nullptr);
    }
    if (ctx) {
        // Closes every connection; their CLOSED callbacks free the Connections.
        lws_context_destroy(ctx);
    }
}

proto::Result<int> StreamServer::listen() {
    lws_context_creation_info info;
    std::memset(&info, 0, sizeof info);
    info.options = LWS_SERVER_OPTION_EXPLICIT_VHOSTS;
    const bool tls = !mConfig.tlsCertPath.empty();
    if (tls) {
        info.options |= LWS_SERVER_OPTION_DO_SSL_GLOBAL_INIT;
    }
    info.user = this;
    lws_context* ctx = lws_create_context(&info);
    if (!ctx) {
        return makeError(ErrorCode::Internal, "lws_create_context failed");
    }
    mContext = ctx;

    lws_context_creation_info vhostInfo;
    std::memset(&vhostInfo, 0, sizeof vhostInfo);
    vhostInfo.vhost_name = "slabcast";
    vhostInfo.port = mConfig.port;
    const bool anyAddress = mConfig.bindAddress.empty() || mConfig.bindAddress == "0.0.0.0";
    vhostInfo.iface = anyAddress ? nullptr : mConfig.bindAddress.c_str();
    if (mConfig.bindAddress.find(':') == std::string::npos) {
        vhostInfo.options |= LWS_SERVER_OPTION_DISABLE_IPV6;
    }
    vhostInfo.protocols = PROTOCOLS;
    if (tls) {
        // lws reads the TLS switch from the vhost's options too, not only the context's.
        vhostInfo.options |= LWS_SERVER_OPTION_DO_SSL_GLOBAL_INIT;
        vhostInfo.ssl_cert_filepath = mConfig.tlsCertPath.c_str();
        vhostInfo.ssl_private_key_filepath = mConfig.tlsKeyPath.c_str();
    }
    mVhost = lws_create_vhost(ctx, &vhostInfo);
    if (!mVhost) {
        return makeError(ErrorCode::IoError,
                         "lws_create_vhost: cannot listen on " + mConfig.bindAddress + ":" +
                             std::to_string(mConfig.port) +
                             (tls ? " (or the TLS certificate/key could not be used)" : ""));
    }
    return lws_get_vhost_listen_port(mVhost);
}

void StreamServer::run() {
    lws_context* ctx = mContext.load();
    while (ctx && !mStop.load()) {
        if (lws_service(ctx, 0) < 0) {
            return;
        }
    }
    if (ctx) {
        closeSessions(ctx);
    }
}

void StreamServer::closeSessions(lws_context* ctx) {
    spdlog::info("stopping ({}): closing {} session(s) with 1001 going away", stopReason(),
                 mConnections.size());
    // Each session is closed from its WRITEABLE callback, which lws calls only once whatever part of
    // a pair it still held has gone out: a client sees a close after whole pairs, never a torn one.
    // The timeout bounds the wait for a reader that never reads (lws then drops it).
    for (const auto& [id, c] : mConnections) {
        c->closing = true;
        lws_set_timeout(c->wsi, PENDING_TIMEOUT_CLOSE_SEND, CLOSE_TIMEOUT_S);
        lws_callback_on_writable(c->wsi);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(CLOSE_TIMEOUT_S + 1);
    while (!mConnections.empty() && std::chrono::steady_clock::now() < deadline) {
        if (lws_service(ctx, 0) < 0) {
            break;
        }
    }
    if (!mConnections.empty()) {
        spdlog::warn("stopping: {} session(s) did not close within {} s", mConnections.size(),
                     CLOSE_TIMEOUT_S);
    }
}

void StreamServer::requestStop(std::string reason) {
    {
        std::lock_guard lock(mReadinessMutex);
        mStopReason = std::move(reason);
    }
    mStop = true;
    wake();
}

void StreamServer::wake() {
    std::lock_guard lock(mContextMutex);
    if (lws_context* ctx = mContext.load()) {
        lws_cancel_service(ctx);
    }
}

void StreamServer::markReady() {
    std::lock_guard lock(mReadinessMutex);
    mNotReadyReason.clear();
}

void StreamServer::markNotReady(std::string reason) {
    std::lock_guard lock(mReadinessMutex);
    mNotReadyReason = reason.empty() ? "not ready" : std::move(reason);
}

std::string StreamServer::stopReason() const {
    std::lock_guard lock(mReadinessMutex);
    return mStopReason;
}

std::string StreamServer::notReadyReason() const {
    std::lock_guard lock(mReadinessMutex);
    return mNotReadyReason;
}

int StreamServer::callback(lws* wsi, int reasonValue, void* user, void* in, std::size_t len) {
    const auto reason = static_cast<lws_callback_reasons>(reasonValue);
    // Nothing may escape into lws (C): every exception ends here, logged, and drops only the
    // connection it happened on.
    try {
        switch (reason) {
            case LWS_CALLBACK_HTTP:
                return onHttp(wsi, user, static_cast<const char*>(in));
            case LWS_CALLBACK_HTTP_WRITEABLE:
                return onHttpWriteable(wsi, user);
            case LWS_CALLBACK_CLOSED_HTTP:
                if (user) {
                    auto* data = static_cast<HttpData*>(user);
                    delete data->body;
                    data->body = nullptr;
                }
                return 0;
            case LWS_CALLBACK_FILTER_PROTOCOL_CONNECTION:
                return onFilter(wsi, user);
            case LWS_CALLBACK_ESTABLISHED:
                return onEstablished(wsi, user);
            case LWS_CALLBACK_RECEIVE: {
                auto* data = static_cast<WsData*>(user);
                return data && data->connection ? onReceive(*data->connection, in, len) : -1;
            }
            case LWS_CALLBACK_SERVER_WRITEABLE: {
                auto* data = static_cast<WsData*>(user);
                return data && data->connection ? onWriteable(*data->connection) : -1;
            }
            case LWS_CALLBACK_TIMER: {
                auto* data = static_cast<WsData*>(user);
                if (data && data->connection) {
                    onTimer(*data->connection);
                }
                return 0;
            }
            case LWS_CALLBACK_CLOSED:
                onClosed(user);
                return 0;
            case LWS_CALLBACK_EVENT_WAIT_CANCELLED:
                onWakeUp();
                return 0;
            default:
                return lws_callback_http_dummy(wsi, reason, user, in, len);
        }
    } catch (const std::exception& e) {
        spdlog::error("lws callback {}: {}", reasonValue, e.what());
    } catch (...) {
        spdlog::error("lws callback {}: unknown exception", reasonValue);
    }
    return -1;
}

int StreamServer::onHttp(lws* wsi, void* user, const char* uri) {
    const std::string path = uri ? uri : "";
    if (lws_hdr_total_length(wsi, WSI_TOKEN_GET_URI) <= 0) {
        lws_return_http_status(wsi, HTTP_STATUS_METHOD_NOT_ALLOWED, nullptr);
        return lws_http_transaction_completed(wsi) ? -1 : 0;
    }
    const char* text = "text/plain; charset=utf-8";
    if (path == "/healthz") {
        return answerHttp(wsi, user, HTTP_STATUS_OK, text, "ok\n");
    }
    if (path == "/readyz") {
        // Liveness (/healthz) says the process serves HTTP; readiness says it can take sessions, so
        // a balancer or Kubernetes sends none before the volumes are resident, while it stops, or
        // while the audit log cannot be written.
        std::string why = notReadyReason();
        if (why.empty()) {
            why = mProtocol.auditUnavailableReason();
        }
        return answerHttp(wsi, user, why.empty() ? HTTP_STATUS_OK : HTTP_STATUS_SERVICE_UNAVAILABLE, text,
                          why.empty() ? "ready\n" : "not ready: " + why + "\n");
    }
    if (path == "/metrics") {
        // Volume ids, identities and load are for the operator: with tokens, only to a bearer of one.
        if (!mProtocol.metricsAuthorized(header(wsi, WSI_TOKEN_HTTP_AUTHORIZATION))) {
            return answerHttp(wsi, user, HTTP_STATUS_UNAUTHORIZED, text,
                              "/metrics needs the header Authorization: Bearer TOKEN\n",
                              "www-authenticate:", "Bearer realm=\"slabcast\"");
        }
        return answerHttp(wsi, user, HTTP_STATUS_OK, "text/plain; version=0.0.4; charset=utf-8",
                          mMetrics.prometheusText() + volumeMetricsText() + linkMetricsText() +
                              mProtocol.identityMetricsText());
    }
    if (!mConfig.webRoot.empty()) {
        const auto file = resolveStaticPath(mConfig.webRoot, path);
        if (!file) {
            lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, nullptr);
            return lws_http_transaction_completed(wsi) ? -1 : 0;
        }
        const int n = lws_serve_http_file(wsi, file->c_str(), mimeTypeFor(*file), nullptr, 0);
        return n < 0 ? -1 : 0;
    }
    if (path == "/" || path == "/index.html") {
        return answerHttp(wsi, user, HTTP_STATUS_OK, "text/html; charset=utf-8", PLACEHOLDER_PAGE);
    }
    lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, nullptr);
    return lws_http_transaction_completed(wsi) ? -1 : 0;
}

int StreamServer::answerHttp(lws* wsi, void* user, unsigned status, const char* type, std::string body,
                             const char* extraName, const char* extraValue) {
    auto* data = static_cast<HttpData*>(user);
    unsigned char buffer[LWS_PRE + 1024];
    unsigned char* start = buffer + LWS_PRE;
    unsigned char* p = start;
    unsigned char* end = buffer + sizeof buffer - 1;
    auto add = [&](const char* name, const char* value) {
        return lws_add_http_header_by_name(wsi, reinterpret_cast<const unsigned char*>(name),
                                           reinterpret_cast<const unsigned char*>(value),
                                           static_cast<int>(std::strlen(value)), &p, end) != 0;
    };
    if (lws_add_http_common_headers(wsi, status, type, body.size(), &p, end) ||
        add("cache-control:", "no-store") || (extraName && add(extraName, extraValue)) ||
        lws_finalize_write_http_header(wsi, start, &p, end)) {
        return 1;
    }
    delete data->body;
    data->body = new std::string(std::move(body));
    lws_callback_on_writable(wsi);
    return 0;
}

int StreamServer::onHttpWriteable(lws* wsi, void* user) {
    auto* data = static_cast<HttpData*>(user);
    if (!data || !data->body) {
        return 0;
    }
    std::vector<unsigned char> buffer(LWS_PRE + data->body->size());
    std::memcpy(buffer.data() + LWS_PRE, data->body->data(), data->body->size());
    const int n = lws_write(wsi, buffer.data() + LWS_PRE, data->body->size(), LWS_WRITE_HTTP_FINAL);
    delete data->body;
    data->body = nullptr;
    if (n < 0) {
        return -1;
    }
    return lws_http_transaction_completed(wsi) ? -1 : 0;
}

int StreamServer::onFilter(lws* wsi, void* user) {
    const lws_protocols* protocol = lws_get_protocol(wsi);
    SessionProtocol::Handshake handshake;
    handshake.subprotocol = protocol && protocol->name ? protocol->name : "";
    handshake.path = header(wsi, WSI_TOKEN_GET_URI);
    handshake.origin = header(wsi, WSI_TOKEN_ORIGIN);
    handshake.tokenArgument = urlArgument(wsi, proto::endpoint().tokenQueryParameter);
    handshake.protocolHeader = header(wsi, WSI_TOKEN_PROTOCOL);
    handshake.volumeArgument = urlArgument(wsi, proto::endpoint().volumeQueryParameter);
    handshake.authorization = header(wsi, WSI_TOKEN_HTTP_AUTHORIZATION);
    char peer[64] = "?";
    lws_get_peer_simple(wsi, peer, sizeof peer);
    handshake.socketPeer = peer;
    if (mConfig.trustProxy) {
        handshake.forwardedFor = header(wsi, WSI_TOKEN_X_FORWARDED_FOR);
    }
    const auto admitted =
        mProtocol.admitAs(handshake, static_cast<int>(mConnections.size()), notReadyReason());
    const auto& refusal = admitted.refusal;
    if (!refusal) {
        auto* data = static_cast<WsData*>(user);
        if (!data) {
            return -1;
        }
        copyInto(data->identity, admitted.identity);
        copyInto(data->auditSession, admitted.session);
        copyInto(data->peer, admitted.peer);
        return 0;
    }
    // The path only: the query may hold a token.
    spdlog::warn("refused websocket from {} for {}: {}", peer, handshake.path, refusal->reason);
    lws_return_http_status(wsi, static_cast<unsigned>(refusal->httpStatus), refusal->reason.c_str());
    return -1;
}

int StreamServer::onEstablished(lws* wsi, void* user) {
    auto* data = static_cast<WsData*>(user);
    auto connection = std::make_unique<Connection>();
    connection->wsi = wsi;
    SessionProtocol::Admission admitted;
    admitted.identity = data->identity;
    admitted.session = data->auditSession;
    admitted.peer = data->peer;
    mProtocol.start(connection->session, mRender.addSession(),
                    urlArgument(wsi, proto::endpoint().volumeQueryParameter),
                    std::chrono::steady_clock::now(), admitted);
    data->connection = connection.get();
    mConnections[connection->session.id] = connection.get();
    mMetrics.sessions++;
    mMetrics.sessionsTotal++;
    Connection& c = *connection.release();
    wantWriteIfQueued(c);
    return 0;
}

void StreamServer::onClosed(void* user) {
    auto* data = static_cast<WsData*>(user);
    if (!data || !data->connection) {
        return;
    }
    Connection* c = data->connection;
    data->connection = nullptr;
    mProtocol.closed(c->session, std::chrono::steady_clock::now());
    mRender.removeSession(c->session.id);
    mConnections.erase(c->session.id);
    mMetrics.sessions--;
    delete c;
}

void StreamServer::requestReload() {
    mReload = true;
    wake();
}

void StreamServer::reload() {
    if (!mConfig.tokenFile.empty()) {
        auto names = mProtocol.reloadTokens();
        if (names) {
            spdlog::info("SIGHUP: token file re-read, {} name(s)", names.value());
        } else {
            spdlog::error("SIGHUP: {}; the tokens read before stay in force", names.error().message);
        }
    }
    if (auto reopened = mProtocol.reopenAuditLog(); !reopened) {
        spdlog::error("SIGHUP: {}", reopened.error().message);
    }
}

void StreamServer::onWakeUp() {
    if (mReload.exchange(false)) {
        reload();
    }
    for (uint64_t id : mRender.takeReady()) {
        const auto it = mConnections.find(id);
        if (it != mConnections.end()) {
            it->second->pairReady = true;
            lws_callback_on_writable(it->second->wsi);
        }
    }
}

int StreamServer::onReceive(Connection& c, const void* in, std::size_t len) {
    if (lws_is_first_fragment(c.wsi)) {
        c.rx.clear();
        c.rxBytes = 0;
        c.rxTooLarge = false;
        c.rxBinary = lws_frame_is_binary(c.wsi) != 0;
    }
    c.rxBytes += len;
    if (!c.rxBinary && !c.rxTooLarge) {
        if (c.rxBytes > mConfig.maxMessageBytes) {
            c.rxTooLarge = true;
            std::string().swap(c.rx);
        } else {
            c.rx.append(static_cast<const char*>(in), len);
        }
    }
    if (!lws_is_final_fragment(c.wsi) || c.closing) {
        return 0;  // a session being closed takes no more commands
    }
    SessionProtocol::Received message;
    message.text.swap(c.rx);
    message.binary = c.rxBinary;
    message.tooLarge = c.rxTooLarge;
    message.bytes = c.rxBytes;
    mProtocol.receive(c.session, message, std::chrono::steady_clock::now());
    wantWriteIfQueued(c);
    return 0;
}

void StreamServer::wantWriteIfQueued(Connection& c) {
    if (!c.session.textOut.empty()) {
        lws_callback_on_writable(c.wsi);
    }
}

int StreamServer::onWriteable(Connection& c) {
    if (c.closing) {
        std::string why = "server stopping: " + stopReason();
        why.resize(std::min<std::size_t>(why.size(), 120));  // a close frame's payload is at most 125 bytes
        lws_close_reason(c.wsi, LWS_CLOSE_STATUS_GOINGAWAY, reinterpret_cast<unsigned char*>(why.data()),
                         why.size());
        return -1;
    }
    SessionState& s = c.session;
    if (s.textOut.empty() && c.pairReady) {
        bool wrote = false;
        if (!writePairIfLinkAllows(c, wrote)) {
            return -1;
        }
        if (wrote) {
            wantWriteIfQueued(c);
            return 0;
        }
    }
    if (s.textOut.empty()) {
        return 0;
    }
    // The size is taken before pop_front destroys the message (ASan: heap-use-after-free).
    const std::string& text = s.textOut.front();
    const std::size_t bytes = text.size();
    c.writeBuffer.resize(LWS_PRE + bytes);
    std::memcpy(c.writeBuffer.data() + LWS_PRE, text.data(), bytes);
    const int n = lws_write(c.wsi, c.writeBuffer.data() + LWS_PRE, bytes, LWS_WRITE_TEXT);
    s.textOut.pop_front();
    if (n < static_cast<int>(bytes)) {
        return -1;
    }
    if (!s.textOut.empty() || (c.pairReady && !c.pairHeld)) {
        lws_callback_on_writable(c.wsi);
    }
    return 0;
}

bool StreamServer::writePairIfLinkAllows(Connection& c, bool& wrote) {
    SessionState& s = c.session;
    sampleLink(c);
    if (const LinkEstimator::Decision d = c.link.mayWrite(); !d.write) {
        // Latest wins at the socket: the pair waits in its outbox, where a newer one replaces it,
        // rather than behind what the link has not delivered yet.
        if (!c.pairHeld) {
            c.pairHeld = true;
            s.link.pairsHeld++;
            mPairsHeld++;
        }
        lws_set_timer_usecs(c.wsi, d.retryIn.count());
        return true;
    }
    const bool waited = c.pairHeld;  // the link was the limit until now
    c.pairReady = false;
    c.pairHeld = false;
    auto delivery = mRender.take(s.id);
    if (delivery.more) {
        // A pair waited behind this h264 frame: it goes as soon as the link allows (the gate above
        // decides at the next writable callback), not at the next link sample.
        c.pairReady = true;
        lws_callback_on_writable(c.wsi);
    }
    if (delivery.error) {
        mProtocol.renderFailed(s, *delivery.error);
        return true;
    }
    if (!delivery.pair) {
        return true;
    }
    const session::EncodedPair& pair = *delivery.pair->pair;
    const proto::FrameHeader h = mProtocol.frameHeaderFor(s, *delivery.pair);
    const auto head = proto::encodeFrameHeader(h);
    const std::size_t size = head.size() + pair.left.size() + pair.right.size();
    c.writeBuffer.resize(LWS_PRE + size);
    unsigned char* p = c.writeBuffer.data() + LWS_PRE;
    std::memcpy(p, head.data(), head.size());
    // An empty payload (h264's right eye) has no data() to copy from: memcpy of null is undefined.
    if (!pair.left.empty()) {
        std::memcpy(p + head.size(), pair.left.data(), pair.left.size());
    }
    if (!pair.right.empty()) {
        std::memcpy(p + head.size() + pair.left.size(), pair.right.data(), pair.right.size());
    }
    if (lws_write(c.wsi, p, size, LWS_WRITE_BINARY) < static_cast<int>(size)) {
        return false;
    }
    c.link.wrote(size, waited);
    mProtocol.pairSent(s, h, size);
    wrote = true;
    // Sample while it drains: the rate is measured over busy time.
    lws_set_timer_usecs(c.wsi, LINK_SAMPLE_US);
    return true;
}

void StreamServer::onTimer(Connection& c) {
    sampleLink(c);
    if (c.pairReady) {
        lws_callback_on_writable(c.wsi);
    } else if (c.link.queuedBytes() > 0) {
        lws_set_timer_usecs(c.wsi, LINK_SAMPLE_US);
    }
}

void StreamServer::sampleLink(Connection& c) {
    c.link.observe(probeSocket(lws_get_socket_fd(c.wsi)));
    SessionState::Link& l = c.session.link;
    l.bytesPerSecond = c.link.bytesPerSecond();
    l.queuedBytes = c.link.queuedBytes();
    l.maxQueuedBytes = c.link.maxQueuedBytes();
    l.queueDelayMs = c.link.queueDelayMs();
    l.rttMs = c.link.rttMs();
    l.minRttMs = c.link.minRttMs();
    // The render side picks interactive pairs that fit the link: tell it when the rate moved.
    const double rate = l.bytesPerSecond;
    if (rate > 0 && std::abs(rate - c.reportedBytesPerSecond) > 0.1 * c.reportedBytesPerSecond) {
        c.reportedBytesPerSecond = rate;
        mRender.setLinkRate(c.session.id, rate);
        setPacingRate(lws_get_socket_fd(c.wsi), LinkEstimator::pacingRate(rate));
    }
}

std::string StreamServer::volumeMetricsText() const {
    std::vector<int64_t> open(mCatalog.entries().size(), 0);
    for (const auto& [id, c] : mConnections) {
        if (c->session.opened && c->session.request.volumeIndex >= 0) {
            open[static_cast<std::size_t>(c->session.request.volumeIndex)]++;
        }
    }
    const std::vector<uint64_t>& opens = mProtocol.opensByVolume();
    std::string out;
    auto series = [&](const proto::MetricSpec& m, auto valueOf) {
        out += proto::metricHead(m);
        for (std::size_t i = 0; i < mCatalog.entries().size(); ++i) {
            out += std::string(m.name) + "{volume=\"" + mCatalog.entries()[i].id + "\"} " +
                   std::to_string(valueOf(i)) + "\n";
        }
    };
    series(proto::metric::VOLUME_SESSIONS, [&](std::size_t i) { return open[i]; });
    series(proto::metric::VOLUME_OPENS, [&](std::size_t i) { return opens[i]; });
    out += proto::metricText(proto::metric::READY, notReadyReason().empty() ? "1" : "0");
    return out;
}

std::string StreamServer::linkMetricsText() const {
    uint64_t queued = 0;
    double worstDelayMs = 0;
    double slowest = 0;
    for (const auto& [id, c] : mConnections) {
        queued += c->session.link.queuedBytes;
        worstDelayMs = std::max(worstDelayMs, c->session.link.queueDelayMs);
        const double rate = c->session.link.bytesPerSecond;
        if (rate > 0 && (slowest == 0 || rate < slowest)) {
            slowest = rate;
        }
    }
    return proto::metricText(proto::metric::LINK_QUEUED_BYTES, std::to_string(queued)) +
           proto::metricText(proto::metric::LINK_QUEUE_DELAY_MAX, std::to_string(worstDelayMs)) +
           proto::metricText(proto::metric::LINK_RATE_MIN, std::to_string(slowest)) +
           proto::metricText(proto::metric::LINK_PAIRS_HELD, std::to_string(mPairsHeld));
}

}  // namespace slabcast::net
