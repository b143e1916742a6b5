#include "net/StreamServer.hpp"

#include <algorithm>
#include <cstring>
#include <exception>

#include <libwebsockets.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "net/Connection.hpp"
#include "net/StaticFiles.hpp"
#include "slabcast/proto/FrameHeader.hpp"
#include "slabcast/proto/MessageCodec.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::net {

using nlohmann::json;
using proto::ErrorCode;
using proto::makeError;

namespace {

// Replies queued for one session beyond this are dropped (and counted): a client that floods the
// server with bad messages cannot make it hold an unbounded backlog of error replies.
constexpr std::size_t MAX_QUEUED_TEXT = 64;

struct WsData {
    Connection* connection;
};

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

const lws_protocols PROTOCOLS[] = {
    {"http", trampoline, sizeof(HttpData), 0, 0, nullptr, 0},
    {"slabcast", trampoline, sizeof(WsData), 4096, 1, nullptr, 0},
    {nullptr, nullptr, 0, 0, 0, nullptr, 0},
};

const char PLACEHOLDER_PAGE[] =
    "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>slabcast</title></head>\n"
    "<body><h1>slabcast-server</h1><p>The browser client is not installed here (start the server with "
    "--web-root DIR to serve one). The websocket endpoint is <code>/stream</code> (subprotocol "
    "<code>slabcast</code>); see <a href=\"/metrics\">/metrics</a> and <a href=\"/healthz\">/healthz</a>."
    "</p></body></html>\n";

bool equalConstantTime(const std::string& a, const std::string& b) {
    unsigned char diff = a.size() == b.size() ? 0 : 1;
    for (std::size_t i = 0; i < a.size(); ++i) {
        diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
    }
    return diff == 0;
}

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

// Catalogue ids are [a-z0-9_-]+ (session/Catalog.hpp) and at most 128 characters (messages.json
// open.volume): only such a string is echoed back in a refusal's body.
bool looksLikeCatalogId(const std::string& id) {
    return !id.empty() && id.size() <= 128 && std::all_of(id.begin(), id.end(), [](char ch) {
        return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '-';
    });
}

}  // namespace

StreamServer::StreamServer(ServerConfig config, const session::Catalog& catalog,
                           session::RenderService& render, session::ServerMetrics& metrics,
                           std::string backendName)
    : mConfig(std::move(config)),
      mCatalog(catalog),
      mRender(render),
      mMetrics(metrics),
      mBackendName(std::move(backendName)),
      mFullReason("the server is full: all " + std::to_string(mConfig.maxSessions) +
                  " sessions (max_sessions) are in use; try again later or another server"),
      mOpensByVolume(catalog.entries().size(), 0) {}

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
            break;
        }
    }
}

void StreamServer::requestStop() {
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
                return onFilter(wsi);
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
    auto* data = static_cast<HttpData*>(user);
    const std::string path = uri ? uri : "";
    if (lws_hdr_total_length(wsi, WSI_TOKEN_GET_URI) <= 0) {
        lws_return_http_status(wsi, HTTP_STATUS_METHOD_NOT_ALLOWED, nullptr);
        return lws_http_transaction_completed(wsi) ? -1 : 0;
    }
    std::string body;
    const char* type = "text/plain; charset=utf-8";
    unsigned status = HTTP_STATUS_OK;
    if (path == "/healthz") {
        body = "ok\n";
    } else if (path == "/readyz") {
        // Liveness (/healthz) says the process serves HTTP; readiness says it can take sessions, so
        // a balancer or Kubernetes sends none before the volumes are resident or while it stops.
        const std::string why = notReadyReason();
        body = why.empty() ? "ready\n" : "not ready: " + why + "\n";
        status = why.empty() ? HTTP_STATUS_OK : HTTP_STATUS_SERVICE_UNAVAILABLE;
    } else if (path == "/metrics") {
        body = mMetrics.prometheusText() + volumeMetricsText();
        type = "text/plain; version=0.0.4; charset=utf-8";
    } else if (!mConfig.webRoot.empty()) {
        const auto file = resolveStaticPath(mConfig.webRoot, path);
        if (!file) {
            lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, nullptr);
            return lws_http_transaction_completed(wsi) ? -1 : 0;
        }
        const int n = lws_serve_http_file(wsi, file->c_str(), mimeTypeFor(*file), nullptr, 0);
        return n < 0 ? -1 : 0;
    } else if (path == "/" || path == "/index.html") {
        body = PLACEHOLDER_PAGE;
        type = "text/html; charset=utf-8";
    } else {
        lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, nullptr);
        return lws_http_transaction_completed(wsi) ? -1 : 0;
    }
    unsigned char buffer[LWS_PRE + 1024];
    unsigned char* start = buffer + LWS_PRE;
    unsigned char* p = start;
    unsigned char* end = buffer + sizeof buffer - 1;
    if (lws_add_http_common_headers(wsi, status, type, body.size(), &p, end) ||
        lws_add_http_header_by_name(wsi, reinterpret_cast<const unsigned char*>("cache-control:"),
                                    reinterpret_cast<const unsigned char*>("no-store"), 8, &p, end) ||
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

int StreamServer::onFilter(lws* wsi) {
    const lws_protocols* protocol = lws_get_protocol(wsi);
    const std::string uri = header(wsi, WSI_TOKEN_GET_URI);
    char peer[64] = "?";
    lws_get_peer_simple(wsi, peer, sizeof peer);
    // The handshake is still HTTP here, so a refusal is an HTTP answer with a reason (a router can
    // try another backend on a 503; a client can say why), not a closed socket.
    auto refuse = [&](unsigned status, const char* why, bool full = false) {
        mMetrics.refusedConnections++;
        if (full) {
            mMetrics.refusedFull++;
        }
        spdlog::warn("refused websocket from {} for {}: {}", peer, uri, why);
        lws_return_http_status(wsi, status, why);
        return -1;
    };
    if (!protocol || std::strcmp(protocol->name, "slabcast") != 0) {
        return refuse(HTTP_STATUS_BAD_REQUEST, "subprotocol slabcast not requested");
    }
    if (uri != proto::endpoint().path) {
        return refuse(HTTP_STATUS_NOT_FOUND, "websocket path is not /stream");
    }
    if (!mConfig.allowedOrigins.empty()) {
        const std::string origin = header(wsi, WSI_TOKEN_ORIGIN);
        bool allowed = origin.empty();  // non-browser clients send none; browsers always do
        for (const auto& o : mConfig.allowedOrigins) {
            allowed = allowed || o == origin;
        }
        if (!allowed) {
            return refuse(HTTP_STATUS_FORBIDDEN, "origin not allowed");
        }
    }
    if (!mConfig.token.empty()) {
        std::string presented;
        char arg[512];
        const std::string name = proto::endpoint().tokenQueryParameter + "=";
        if (const char* v = lws_get_urlarg_by_name(wsi, name.c_str(), arg, sizeof arg)) {
            presented = v;
        }
        if (presented.empty()) {
            // "slabcast, slabcast.token.T" in Sec-WebSocket-Protocol.
            const std::string list = header(wsi, WSI_TOKEN_PROTOCOL);
            const std::string& prefix = proto::endpoint().tokenSubprotocolPrefix;
            std::size_t start = 0;
            while (start < list.size()) {
                std::size_t end = list.find(',', start);
                end = end == std::string::npos ? list.size() : end;
                std::string item = list.substr(start, end - start);
                const auto b = item.find_first_not_of(' ');
                const auto e = item.find_last_not_of(' ');
                item = b == std::string::npos ? "" : item.substr(b, e - b + 1);
                if (item.rfind(prefix, 0) == 0) {
                    presented = item.substr(prefix.size());
                }
                start = end + 1;
            }
        }
        if (!equalConstantTime(presented, mConfig.token)) {
            return refuse(HTTP_STATUS_UNAUTHORIZED, presented.empty() ? "no token" : "wrong token");
        }
    }
    if (const std::string why = notReadyReason(); !why.empty()) {
        return refuse(HTTP_STATUS_SERVICE_UNAVAILABLE, ("not ready: " + why).c_str());
    }
    // A router that hashes ?volume= may send a session to a server without that volume: 404, so
    // that it (nginx: proxy_next_upstream http_404) or the client can try another.
    const std::string volume = urlArgument(wsi, proto::endpoint().volumeQueryParameter);
    if (!volume.empty() && !mCatalog.find(volume)) {
        const std::string why = looksLikeCatalogId(volume)
                                    ? "volume " + volume + " is not held by this server"
                                    : std::string("volume= must be a catalogue id ([a-z0-9_-], at most 128)");
        return refuse(HTTP_STATUS_NOT_FOUND, why.c_str());
    }
    if (static_cast<int>(mConnections.size()) >= mConfig.maxSessions) {
        return refuse(HTTP_STATUS_SERVICE_UNAVAILABLE, mFullReason.c_str(), true);
    }
    return 0;
}

int StreamServer::onEstablished(lws* wsi, void* user) {
    auto* data = static_cast<WsData*>(user);
    auto connection = std::make_unique<Connection>();
    connection->wsi = wsi;
    connection->id = mRender.addSession();
    connection->request.view = proto::View::defaults();
    connection->request.settings = mConfig.defaults;
    connection->tokens = mConfig.commandBurst;
    connection->started = connection->lastRefill = std::chrono::steady_clock::now();
    connection->urlVolume = urlArgument(wsi, proto::endpoint().volumeQueryParameter);
    data->connection = connection.get();
    mConnections[connection->id] = connection.get();
    mMetrics.sessions++;
    mMetrics.sessionsTotal++;
    Connection& c = *connection.release();
    queueText(c, helloMessage());
    return 0;
}

void StreamServer::onClosed(void* user) {
    auto* data = static_cast<WsData*>(user);
    if (!data || !data->connection) {
        return;
    }
    Connection* c = data->connection;
    data->connection = nullptr;
    mRender.removeSession(c->id);
    mConnections.erase(c->id);
    mMetrics.sessions--;
    delete c;
}

void StreamServer::onWakeUp() {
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
    if (!lws_is_final_fragment(c.wsi)) {
        return 0;
    }
    mMetrics.commands++;
    c.stats.commands++;
    if (c.rxBinary) {
        queueError(c,
                   makeError(ErrorCode::BadMessage,
                             "binary messages are not part of the protocol: control "
                             "messages are JSON text (got " +
                                 std::to_string(c.rxBytes) + " binary bytes)"),
                   std::nullopt);
    } else if (c.rxTooLarge) {
        queueError(c,
                   makeError(ErrorCode::TooLarge, "message must be at most " +
                                                      std::to_string(mConfig.maxMessageBytes) +
                                                      " bytes, got " + std::to_string(c.rxBytes)),
                   std::nullopt);
    } else {
        handleMessage(c, c.rx);
    }
    c.rx.clear();
    return 0;
}

bool StreamServer::takeCommandToken(Connection& c) {
    const auto now = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(now - c.lastRefill).count();
    c.lastRefill = now;
    c.tokens = std::min(mConfig.commandBurst, c.tokens + dt * mConfig.maxCommandsPerS);
    if (c.tokens < 1) {
        return false;
    }
    c.tokens -= 1;
    return true;
}

void StreamServer::handleMessage(Connection& c, const std::string& text) {
    std::optional<uint32_t> seq;
    auto parsed = proto::parseClientMessage(text, seq);
    // Views are latest-wins: one over the rate is merged into the session's pending view like any
    // other, and the render service renders the newest when the session's turn comes, so the last
    // view of a fast drag or a burst is never lost and nothing queues. The token bucket limits what
    // costs more than a merge: open, settings, ping, stats (each a reply or a fresh render) and
    // messages that do not parse (each an error reply).
    const bool view = parsed && parsed.value().type == "view";
    if (!view && !takeCommandToken(c)) {
        queueError(
            c,
            makeError(ErrorCode::RateLimited, "commands must come at most " +
                                                  std::to_string(static_cast<int>(mConfig.maxCommandsPerS)) +
                                                  " a second (bursts of " +
                                                  std::to_string(static_cast<int>(mConfig.commandBurst)) +
                                                  "); this one was dropped"),
            seq);
        return;
    }
    if (!parsed) {
        queueError(c, parsed.error(), seq);
        return;
    }
    const proto::ClientMessage& m = parsed.value();
    if (m.type == "open") {
        const std::string id = m.body.at("volume");
        const auto index = mCatalog.find(id);
        if (!index) {
            std::string ids;
            for (const auto& e : mCatalog.entries()) {
                ids += (ids.empty() ? "" : ", ") + e.id;
            }
            json shown = id;
            queueError(c,
                       makeError(ErrorCode::UnknownVolume,
                                 "open.volume must be a catalogue id (" + ids + "), got " +
                                     shown.dump(-1, ' ', false, json::error_handler_t::replace)),
                       seq);
            return;
        }
        if (!c.urlVolume.empty() && id != c.urlVolume) {
            // The router placed this session by the URL's volume; another would defeat it.
            queueError(c,
                       makeError(ErrorCode::UnknownVolume, "open.volume must be the volume the URL named (" +
                                                               c.urlVolume + "), got " + id),
                       seq);
            return;
        }
        if (m.body.contains("view")) {
            proto::View updated = c.request.view;
            if (auto r = applyViewChecked(updated, m); !r) {
                queueError(c, r.error(), seq);
                return;
            }
            c.request.view = updated;
        }
        mOpensByVolume[static_cast<std::size_t>(*index)]++;
        c.request.volumeIndex = *index;
        c.request.seq = seq.value_or(c.request.seq);
        c.opened = true;
        queueText(
            c, json{{"type", "opened"}, {"volume", id}, {"view", proto::viewToJson(c.request.view)}}.dump());
        mRender.submit(c.id, c.request, false);
    } else if (m.type == "view") {
        c.stats.views++;
        if (!c.opened) {
            queueError(
                c, makeError(ErrorCode::BadMessage, "view before open: open a volume of the catalogue first"),
                seq);
            return;
        }
        proto::View updated = c.request.view;
        if (auto r = applyViewChecked(updated, m); !r) {
            queueError(c, r.error(), seq);
            return;
        }
        c.request.view = updated;
        c.request.seq = seq.value_or(c.request.seq);
        mRender.submit(c.id, c.request, true);
    } else if (m.type == "settings") {
        session::applySettings(c.request.settings, m.body);
        json reply = session::settingsToJson(c.request.settings);
        reply["type"] = "settings";
        queueText(c, reply.dump());
        if (c.opened) {
            mRender.submit(c.id, c.request, false);
        }
    } else if (m.type == "ping") {
        json reply = {{"type", "pong"},
                      {"server_time_ms", std::chrono::duration_cast<std::chrono::milliseconds>(
                                             std::chrono::system_clock::now().time_since_epoch())
                                             .count()}};
        if (m.body.contains("id")) {
            reply["id"] = m.body.at("id");
        }
        queueText(c, reply.dump());
    } else if (m.type == "stats") {
        queueText(c, statsMessage(c));
    }
}

proto::Result<void> StreamServer::applyViewChecked(proto::View& view, const proto::ClientMessage& m) const {
    proto::View updated = view;
    if (auto r = proto::applyViewCommand(updated, m); !r) {
        return r;
    }
    const int64_t pixels = int64_t{updated.image.width} * updated.image.height;
    if (pixels > mConfig.maxImagePixels) {
        return makeError(ErrorCode::TooLarge, "view.image width x height must be at most " +
                                                  std::to_string(mConfig.maxImagePixels) + " pixels, got " +
                                                  std::to_string(updated.image.width) + "x" +
                                                  std::to_string(updated.image.height));
    }
    view = updated;
    return {};
}

void StreamServer::queueText(Connection& c, std::string text) {
    if (c.textOut.size() >= MAX_QUEUED_TEXT) {
        c.stats.droppedText++;
        return;
    }
    c.textOut.push_back(std::move(text));
    lws_callback_on_writable(c.wsi);
}

void StreamServer::queueError(Connection& c, const proto::Error& error, std::optional<uint32_t> seq) {
    mMetrics.countError(error.code);
    c.stats.errors++;
    queueText(c, proto::errorMessage(error, seq).dump(-1, ' ', false, json::error_handler_t::replace));
}

int StreamServer::onWriteable(Connection& c) {
    if (c.textOut.empty() && c.pairReady) {
        c.pairReady = false;
        auto delivery = mRender.take(c.id);
        if (delivery.error) {
            queueError(c, *delivery.error, c.request.seq);
        } else if (delivery.pair) {
            const session::EncodedPair& pair = *delivery.pair->pair;
            proto::FrameHeader h = pair.header;
            h.frameId = ++c.frameId;
            h.seq = delivery.pair->seq;
            h.errorCentiCounts = delivery.pair->errorCentiCounts;
            const auto head = proto::encodeFrameHeader(h);
            const std::size_t size = head.size() + pair.left.size() + pair.right.size();
            c.writeBuffer.resize(LWS_PRE + size);
            unsigned char* p = c.writeBuffer.data() + LWS_PRE;
            std::memcpy(p, head.data(), head.size());
            std::memcpy(p + head.size(), pair.left.data(), pair.left.size());
            std::memcpy(p + head.size() + pair.left.size(), pair.right.data(), pair.right.size());
            if (lws_write(c.wsi, p, size, LWS_WRITE_BINARY) < static_cast<int>(size)) {
                return -1;
            }
            mMetrics.bytesSent += size;
            (h.isFinal() ? mMetrics.pairsFinal : mMetrics.pairsInteractive)++;
            (h.isFinal() ? c.stats.pairsFinal : c.stats.pairsInteractive)++;
            if (!h.isFinal()) {
                const std::size_t slot =
                    std::min<std::size_t>(h.setting, session::ServerMetrics::MAX_LADDER_STEPS);
                mMetrics.interactiveBySetting[slot]++;
                c.stats.interactiveBySetting[std::min<std::size_t>(
                    slot, c.stats.interactiveBySetting.size() - 1)]++;
            }
            c.stats.lastSetting = h.setting == proto::FRAME_SETTING_UNMEASURED ? -1 : h.setting;
            c.stats.lastErrorCounts =
                h.errorCentiCounts == proto::FRAME_ERROR_UNMEASURED ? -1 : h.errorCentiCounts / 100.0;
            if (!c.stats.sentAny || c.stats.lastSeqSent != h.seq) {
                c.stats.distinctSeqsSent++;
            }
            c.stats.sentAny = true;
            c.stats.lastSeqSent = h.seq;
            c.stats.bytesSent += size;
            c.stats.renderUs += h.renderUs;
            c.stats.encodeUs += h.encodeUs;
            if (!c.textOut.empty()) {
                lws_callback_on_writable(c.wsi);
            }
            return 0;
        }
    }
    if (c.textOut.empty()) {
        return 0;
    }
    // The size is taken before pop_front destroys the message (ASan: heap-use-after-free).
    const std::string& text = c.textOut.front();
    const std::size_t bytes = text.size();
    c.writeBuffer.resize(LWS_PRE + bytes);
    std::memcpy(c.writeBuffer.data() + LWS_PRE, text.data(), bytes);
    const int n = lws_write(c.wsi, c.writeBuffer.data() + LWS_PRE, bytes, LWS_WRITE_TEXT);
    c.textOut.pop_front();
    if (n < static_cast<int>(bytes)) {
        return -1;
    }
    if (!c.textOut.empty() || c.pairReady) {
        lws_callback_on_writable(c.wsi);
    }
    return 0;
}

std::string StreamServer::helloMessage() const {
    json presets = json::array();
    for (const auto& p : proto::windowPresets()) {
        presets.push_back({{"name", p.name}, {"level", p.level}, {"width", p.width}});
    }
    json encodings = json::array();
    for (int i = 0; i < proto::ENCODING_COUNT; ++i) {
        encodings.push_back(std::string(proto::encodingName(static_cast<proto::Encoding>(i))));
    }
    json defaults = session::settingsToJson(mConfig.defaults);
    defaults["idle_final_ms"] = mConfig.idleFinalMs;
    return json{{"type", "hello"},
                {"protocol", proto::endpoint().subprotocol},
                {"protocol_version", proto::protocolVersion()},
                {"server_version", mConfig.serverVersion},
                {"backend", mBackendName},
                {"volumes", mRender.volumesJson()},
                {"limits",
                 {{"max_sessions", mConfig.maxSessions},
                  {"max_message_bytes", mConfig.maxMessageBytes},
                  {"max_image_pixels", mConfig.maxImagePixels},
                  {"max_commands_per_s", mConfig.maxCommandsPerS},
                  {"command_burst", mConfig.commandBurst},
                  {"idle_final_ms", mConfig.idleFinalMs}}},
                {"presets", presets},
                {"encodings", encodings},
                {"defaults", defaults},
                {"quality_ladder", mConfig.qualityLadder},
                {"renderer_options", mConfig.rendererOptions},
                {"view", proto::viewToJson(proto::View::defaults())}}
        .dump();
}

std::string StreamServer::volumeMetricsText() const {
    std::vector<int64_t> open(mCatalog.entries().size(), 0);
    for (const auto& [id, c] : mConnections) {
        if (c->opened && c->request.volumeIndex >= 0) {
            open[static_cast<std::size_t>(c->request.volumeIndex)]++;
        }
    }
    std::string out;
    auto series = [&](const char* name, const char* type, const char* help, auto valueOf) {
        out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " " + type + "\n";
        for (std::size_t i = 0; i < mCatalog.entries().size(); ++i) {
            out += std::string(name) + "{volume=\"" + mCatalog.entries()[i].id + "\"} " +
                   std::to_string(valueOf(i)) + "\n";
        }
    };
    series("slabcast_volume_sessions", "gauge", "Open sessions by the volume they opened.",
           [&](std::size_t i) { return open[i]; });
    series("slabcast_volume_opens_total", "counter", "Open messages accepted, by volume.",
           [&](std::size_t i) { return mOpensByVolume[i]; });
    out +=
        "# HELP slabcast_ready 1 when the server takes sessions (/readyz answers 200).\n"
        "# TYPE slabcast_ready gauge\nslabcast_ready " +
        std::string(notReadyReason().empty() ? "1" : "0") + "\n";
    return out;
}

std::string StreamServer::statsMessage(const Connection& c) const {
    const auto& s = c.stats;
    const uint64_t pairs = s.pairsFinal + s.pairsInteractive;
    // {"s2p1": 12, ...} by hello's quality_ladder names; "other" for a fixed setting not on it.
    json interactiveBySetting = json::object();
    for (std::size_t i = 0; i < s.interactiveBySetting.size(); ++i) {
        if (s.interactiveBySetting[i] == 0) {
            continue;
        }
        const bool named = i < mConfig.qualityLadder.size() && i + 1 < s.interactiveBySetting.size();
        interactiveBySetting[named ? mConfig.qualityLadder[i].value("setting", "other") : "other"] =
            s.interactiveBySetting[i];
    }
    const double uptime = std::chrono::duration<double>(std::chrono::steady_clock::now() - c.started).count();
    return json{{"type", "stats"},
                {"commands", s.commands},
                {"views", s.views},
                {"pairs_sent", pairs},
                {"pairs_final", s.pairsFinal},
                {"pairs_interactive", s.pairsInteractive},
                {"pairs_coalesced", s.views > s.distinctSeqsSent ? s.views - s.distinctSeqsSent : 0},
                {"bytes_sent", s.bytesSent},
                {"errors", s.errors},
                {"replies_dropped", s.droppedText},
                {"interactive_by_setting", interactiveBySetting},
                {"last_setting", s.lastSetting < 0 ? json() : json(s.lastSetting)},
                {"last_error_counts", s.lastErrorCounts < 0 ? json() : json(s.lastErrorCounts)},
                {"render_ms_mean",
                 pairs ? static_cast<double>(s.renderUs) / 1000.0 / static_cast<double>(pairs) : 0.0},
                {"encode_ms_mean",
                 pairs ? static_cast<double>(s.encodeUs) / 1000.0 / static_cast<double>(pairs) : 0.0},
                {"uptime_s", uptime}}
        .dump();
}

}  // namespace slabcast::net
