#include "net/SessionProtocol.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <random>

#include "access/PeerAddress.hpp"
#include "slabcast/proto/MetricNames.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::net {

using nlohmann::json;
using proto::ErrorCode;
using proto::makeError;

namespace {

// Catalogue ids are [a-z0-9_-]+ (session/Catalog.hpp) and at most 128 characters (messages.json
// open.volume): only such a string is echoed back in a refusal's body.
bool looksLikeCatalogId(const std::string& id) {
    return !id.empty() && id.size() <= 128 && std::all_of(id.begin(), id.end(), [](char ch) {
        return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '-';
    });
}

std::string trimmed(const std::string& s) {
    const auto b = s.find_first_not_of(' ');
    const auto e = s.find_last_not_of(' ');
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::string randomInstanceId() {
    std::random_device random;
    char text[16];
    std::snprintf(text, sizeof text, "%08x", static_cast<unsigned>(random()));
    return text;
}

// "Bearer T" (the scheme in any case, RFC 6750) as T; "" for anything else.
std::string bearerToken(const std::string& authorization) {
    const std::string scheme = "bearer ";
    if (authorization.size() <= scheme.size()) {
        return {};
    }
    for (std::size_t i = 0; i < scheme.size(); ++i) {
        if (std::tolower(static_cast<unsigned char>(authorization[i])) != scheme[i]) {
            return {};
        }
    }
    return trimmed(authorization.substr(scheme.size()));
}

}  // namespace

SessionProtocol::SessionProtocol(ServerConfig config, const session::Catalog& catalog,
                                 session::ServerMetrics& metrics, std::string backendName, RenderHooks render)
    : mConfig(std::move(config)),
      mCatalog(catalog),
      mMetrics(metrics),
      mBackendName(std::move(backendName)),
      mRender(std::move(render)),
      mFullReason("the server is full: all " + std::to_string(mConfig.maxSessions) +
                  " sessions (max_sessions) are in use; try again later or another server"),
      mRateLimitedReason("commands must come at most " +
                         std::to_string(static_cast<int>(mConfig.maxCommandsPerS)) + " a second (bursts of " +
                         std::to_string(static_cast<int>(mConfig.commandBurst)) + "); this one was dropped"),
      mOpensByVolume(catalog.entries().size(), 0),
      mTokens(mConfig.tokens),
      mInstance(randomInstanceId()) {}

std::string SessionProtocol::presentedToken(const Handshake& handshake) {
    if (!handshake.tokenArgument.empty()) {
        return handshake.tokenArgument;
    }
    if (std::string bearer = bearerToken(handshake.authorization); !bearer.empty()) {
        return bearer;
    }
    // "slabcast, slabcast.token.T" in Sec-WebSocket-Protocol: browsers cannot set other headers.
    std::string presented;
    const std::string& list = handshake.protocolHeader;
    const std::string& prefix = proto::endpoint().tokenSubprotocolPrefix;
    std::size_t start = 0;
    while (start < list.size()) {
        std::size_t end = list.find(',', start);
        end = end == std::string::npos ? list.size() : end;
        const std::string item = trimmed(list.substr(start, end - start));
        if (item.rfind(prefix, 0) == 0) {
            presented = item.substr(prefix.size());
        }
        start = end + 1;
    }
    return presented;
}

std::optional<SessionProtocol::Refusal> SessionProtocol::check(const Handshake& handshake, int openSessions,
                                                               const std::string& notReadyReason,
                                                               std::string& identity) const {
    // The handshake is still HTTP, so a refusal is an HTTP answer with a reason (a router can try
    // another backend on a 503; a client can say why), not a closed socket.
    auto refuse = [&](int status, std::string why, bool full = false) {
        mMetrics.refusedConnections++;
        if (full) {
            mMetrics.refusedFull++;
        }
        return Refusal{status, std::move(why), full};
    };
    if (handshake.subprotocol != proto::endpoint().subprotocol) {
        return refuse(400, "subprotocol slabcast not requested");
    }
    if (handshake.path != proto::endpoint().path) {
        return refuse(404, "websocket path is not /stream");
    }
    if (!mConfig.allowedOrigins.empty()) {
        // Non-browser clients send no Origin; browsers always do, so only theirs can be checked.
        const bool allowed = handshake.origin.empty() ||
                             std::find(mConfig.allowedOrigins.begin(), mConfig.allowedOrigins.end(),
                                       handshake.origin) != mConfig.allowedOrigins.end();
        if (!allowed) {
            return refuse(403, "origin not allowed");
        }
    }
    if (!mTokens.empty()) {
        const std::string presented = presentedToken(handshake);
        auto name = mTokens.identityOf(presented);
        if (!name) {
            return refuse(401, presented.empty() ? "no token" : "wrong token");
        }
        identity = std::move(*name);
    } else {
        identity = ANONYMOUS;
    }
    if (!notReadyReason.empty()) {
        return refuse(503, "not ready: " + notReadyReason);
    }
    // A router that hashes ?volume= may send a session to a server without that volume: 404, so
    // that it (nginx: proxy_next_upstream http_404) or the client can try another.
    const std::string& volume = handshake.volumeArgument;
    if (!volume.empty() && !mCatalog.find(volume)) {
        return refuse(404, looksLikeCatalogId(volume)
                               ? "volume " + volume + " is not held by this server"
                               : std::string("volume= must be a catalogue id ([a-z0-9_-], at most 128)"));
    }
    if (openSessions >= mConfig.maxSessions) {
        return refuse(503, mFullReason, true);
    }
    return std::nullopt;
}

std::optional<SessionProtocol::Refusal> SessionProtocol::admit(const Handshake& handshake, int openSessions,
                                                               const std::string& notReadyReason) {
    return admitAs(handshake, openSessions, notReadyReason).refusal;
}

SessionProtocol::Admission SessionProtocol::admitAs(const Handshake& handshake, int openSessions,
                                                    const std::string& notReadyReason) {
    Admission a;
    a.peer = access::auditPeer(handshake.socketPeer, handshake.forwardedFor, mConfig.trustProxy);
    a.refusal = check(handshake, openSessions, notReadyReason, a.identity);
    if (!a.refusal) {
        a.session = mInstance + "-" + std::to_string(mNextAuditSession++);
    }
    if (!mAudit) {
        return a;
    }
    json line = {{"event", "connect"},
                 {"identity", a.identity.empty() ? json() : json(a.identity)},
                 {"peer", a.peer},
                 {"session", a.session.empty() ? json() : json(a.session)},
                 {"status", a.refusal ? a.refusal->httpStatus : 101}};
    // The URL's volume only when it is one of ours: anything else a client sent is not logged.
    if (!handshake.volumeArgument.empty() && mCatalog.find(handshake.volumeArgument)) {
        line["volume"] = handshake.volumeArgument;
    }
    if (a.refusal) {
        line["reason"] = a.refusal->reason;
    }
    if (!mAudit->record(std::move(line)) && !a.refusal) {
        // Never a session without its record: the action waits for the log (or another server).
        mMetrics.refusedConnections++;
        a.refusal = Refusal{503, "audit log unavailable", false};
        a.session.clear();
    }
    return a;
}

void SessionProtocol::start(SessionState& s, uint64_t id, std::string urlVolume, Clock::time_point now,
                            const Admission& admitted) {
    s.id = id;
    s.identity = admitted.identity.empty() ? std::string(ANONYMOUS) : admitted.identity;
    s.auditSession = admitted.session;
    s.peer = admitted.peer;
    auto& counters = mByIdentity[s.identity];
    counters.sessions++;
    counters.sessionsTotal++;
    s.request.view = proto::View::defaults();
    s.request.settings = mConfig.defaults;
    s.tokens = mConfig.commandBurst;
    s.started = s.lastRefill = now;
    s.urlVolume = std::move(urlVolume);
    queueText(s, helloMessage());
}

void SessionProtocol::receive(SessionState& s, const Received& message, Clock::time_point now) {
    mMetrics.commands++;
    s.stats.commands++;
    if (message.binary) {
        queueError(
            s,
            makeError(ErrorCode::BadMessage,
                      "binary messages are not part of the protocol: control messages are JSON text (got " +
                          std::to_string(message.bytes) + " binary bytes)"),
            std::nullopt);
    } else if (message.tooLarge) {
        queueError(s,
                   makeError(ErrorCode::TooLarge, "message must be at most " +
                                                      std::to_string(mConfig.maxMessageBytes) +
                                                      " bytes, got " + std::to_string(message.bytes)),
                   std::nullopt);
    } else {
        dispatch(s, message.text, now);
    }
}

bool SessionProtocol::takeCommandToken(SessionState& s, Clock::time_point now) const {
    const double dt = std::max(0.0, std::chrono::duration<double>(now - s.lastRefill).count());
    s.lastRefill = now;
    s.tokens = std::min(mConfig.commandBurst, s.tokens + dt * mConfig.maxCommandsPerS);
    if (s.tokens < 1) {
        return false;
    }
    s.tokens -= 1;
    return true;
}

void SessionProtocol::dispatch(SessionState& s, const std::string& text, Clock::time_point now) {
    std::optional<uint32_t> seq;
    auto parsed = proto::parseClientMessage(text, seq);
    // Views are latest-wins: one over the rate is merged into the session's pending view like any
    // other, and the render service renders the newest when the session's turn comes, so the last
    // view of a fast drag or a burst is never lost and nothing queues. The token bucket limits what
    // costs more than a merge: open, settings, ping, stats (each a reply or a fresh render) and
    // messages that do not parse (each an error reply).
    // An ack costs no reply either (unless it lies), one a pair: never limited.
    const bool cheap = parsed && (parsed.value().type == "view" || parsed.value().type == "ack");
    if (!cheap && !takeCommandToken(s, now)) {
        queueError(s, makeError(ErrorCode::RateLimited, mRateLimitedReason), seq);
        return;
    }
    if (!parsed) {
        queueError(s, parsed.error(), seq);
        return;
    }
    const proto::ClientMessage& m = parsed.value();
    if (m.type == "open") {
        onOpen(s, m, seq);
    } else if (m.type == "view") {
        onView(s, m, seq);
    } else if (m.type == "settings") {
        onSettings(s, m);
    } else if (m.type == "ping") {
        onPing(s, m);
    } else if (m.type == "stats") {
        queueText(s, statsMessage(s, now));
    } else if (m.type == "ack") {
        onAck(s, m, now);
    } else if (m.type == "keyframe" && mRender.keyframe) {
        mRender.keyframe(s.id);  // no reply; a spam is bounded by the bucket and keyframe_interval_ms
    }
}

void SessionProtocol::onAck(SessionState& s, const proto::ClientMessage& m, Clock::time_point now) const {
    const auto seq = m.body.at("seq").get<uint32_t>();
    const auto it =
        std::find_if(s.unacked.begin(), s.unacked.end(), [seq](const auto& e) { return e.first == seq; });
    if (it == s.unacked.end()) {
        const std::string last = s.stats.sentAny ? std::to_string(s.stats.lastSeqSent) : "none";
        queueError(s,
                   makeError(ErrorCode::BadField,
                             "ack.seq must be the seq of a pair sent and not yet acknowledged "
                             "(the last pair sent has seq " +
                                 last + "), got " + std::to_string(seq)),
                   seq);
        return;
    }
    s.link.acks++;
    s.videoUnacked = 0;
    s.link.ackDelayMs = std::chrono::duration<double, std::milli>(now - it->second).count();
    s.unacked.erase(s.unacked.begin(), std::next(it));
}

void SessionProtocol::videoUnacknowledged(SessionState& s) const {
    s.videoUnacked = 0;
    s.request.settings.interactiveEncoding = proto::Encoding::Jpeg;
    queueSettings(s);
    mRender.submit(s.id, s.request, false);
}

void SessionProtocol::queueSettings(SessionState& s) const {
    json reply = session::settingsToJson(s.request.settings);
    reply["type"] = "settings";
    queueText(s, reply.dump());
}

void SessionProtocol::onOpen(SessionState& s, const proto::ClientMessage& m, std::optional<uint32_t> seq) {
    const std::string id = m.body.at("volume");
    const auto index = mCatalog.find(id);
    if (!index) {
        std::string ids;
        for (const auto& e : mCatalog.entries()) {
            ids += (ids.empty() ? "" : ", ") + e.id;
        }
        const json shown = id;
        audit(s, {{"event", "open_failed"}, {"reason", "not a catalogue id"}});
        queueError(s,
                   makeError(ErrorCode::UnknownVolume,
                             "open.volume must be a catalogue id (" + ids + "), got " +
                                 shown.dump(-1, ' ', false, json::error_handler_t::replace)),
                   seq);
        return;
    }
    if (!s.urlVolume.empty() && id != s.urlVolume) {
        // The router placed this session by the URL's volume; another would defeat it.
        audit(s, {{"event", "open_failed"}, {"volume", id}, {"reason", "not the URL's volume"}});
        queueError(s,
                   makeError(ErrorCode::UnknownVolume,
                             "open.volume must be the volume the URL named (" + s.urlVolume + "), got " + id),
                   seq);
        return;
    }
    if (m.body.contains("view")) {
        proto::View updated = s.request.view;
        if (auto r = applyViewChecked(updated, m); !r) {
            audit(s, {{"event", "open_failed"}, {"volume", id}, {"reason", r.error().message}});
            queueError(s, r.error(), seq);
            return;
        }
        s.request.view = updated;
    }
    if (!audit(s, {{"event", "open"}, {"volume", id}})) {
        queueError(
            s,
            makeError(ErrorCode::IoError,
                      "audit log unavailable: the volume is not opened without a record; try again later"),
            seq);
        return;
    }
    mByIdentity[s.identity].opensTotal++;
    s.auditVolume = id;
    mOpensByVolume[static_cast<std::size_t>(*index)]++;
    s.request.volumeIndex = *index;
    s.request.seq = seq.value_or(s.request.seq);
    s.opened = true;
    queueText(s,
              json{{"type", "opened"}, {"volume", id}, {"view", proto::viewToJson(s.request.view)}}.dump());
    mRender.submit(s.id, s.request, false);
}

void SessionProtocol::onView(SessionState& s, const proto::ClientMessage& m,
                             std::optional<uint32_t> seq) const {
    s.stats.views++;
    if (!s.opened) {
        queueError(s,
                   makeError(ErrorCode::BadMessage, "view before open: open a volume of the catalogue first"),
                   seq);
        return;
    }
    proto::View updated = s.request.view;
    if (auto r = applyViewChecked(updated, m); !r) {
        queueError(s, r.error(), seq);
        return;
    }
    s.request.view = updated;
    s.request.seq = seq.value_or(s.request.seq);
    mRender.submit(s.id, s.request, true);
}

void SessionProtocol::onSettings(SessionState& s, const proto::ClientMessage& m) const {
    session::applySettings(s.request.settings, m.body);
    queueSettings(s);
    if (s.opened) {
        mRender.submit(s.id, s.request, false);
    }
}

void SessionProtocol::onPing(SessionState& s, const proto::ClientMessage& m) const {
    json reply = {{"type", "pong"},
                  {"server_time_ms", std::chrono::duration_cast<std::chrono::milliseconds>(
                                         std::chrono::system_clock::now().time_since_epoch())
                                         .count()}};
    if (m.body.contains("id")) {
        reply["id"] = m.body.at("id");
    }
    queueText(s, reply.dump());
}

proto::Result<void> SessionProtocol::applyViewChecked(proto::View& view,
                                                      const proto::ClientMessage& m) const {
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

void SessionProtocol::queueText(SessionState& s, std::string text) const {
    if (s.textOut.size() >= MAX_QUEUED_TEXT) {
        s.stats.droppedText++;
        return;
    }
    s.textOut.push_back(std::move(text));
}

void SessionProtocol::queueError(SessionState& s, const proto::Error& error,
                                 std::optional<uint32_t> seq) const {
    mMetrics.countError(error.code);
    s.stats.errors++;
    queueText(s, proto::errorMessage(error, seq).dump(-1, ' ', false, json::error_handler_t::replace));
}

void SessionProtocol::renderFailed(SessionState& s, const proto::Error& error) const {
    queueError(s, error, s.request.seq);
}

proto::FrameHeader SessionProtocol::frameHeaderFor(SessionState& s, const session::OutgoingPair& pair) const {
    proto::FrameHeader h = pair.pair->header;
    h.frameId = ++s.frameId;
    h.seq = pair.seq;
    h.errorCentiCounts =
        pair.errorCentiCounts;  // the step's error as known now (a cached pair's may be older)
    return h;
}

void SessionProtocol::pairSent(SessionState& s, const proto::FrameHeader& h, std::size_t bytes,
                               Clock::time_point now) const {
    s.unacked.emplace_back(h.seq, now);
    if (s.unacked.size() > MAX_UNACKED_PAIRS) {
        s.unacked.pop_front();
    }
    if (h.encoding == proto::Encoding::H264 && s.link.acks > 0 && ++s.videoUnacked >= VIDEO_UNACKED_LIMIT) {
        videoUnacknowledged(s);
    }
    mMetrics.bytesSent += bytes;
    (h.isFinal() ? mMetrics.pairsFinal : mMetrics.pairsInteractive)++;
    (h.isFinal() ? s.stats.pairsFinal : s.stats.pairsInteractive)++;
    if (h.isFinal()) {
        s.stats.lastFinalEncoding = static_cast<int>(h.encoding);
    } else {
        const std::size_t slot = std::min<std::size_t>(h.setting, session::ServerMetrics::MAX_LADDER_STEPS);
        mMetrics.interactiveBySetting[slot]++;
        s.stats.interactiveBySetting[std::min<std::size_t>(slot, s.stats.interactiveBySetting.size() - 1)]++;
        if (h.encoding == proto::Encoding::Jpeg && h.quality > 0) {
            s.stats.lastJpegQuality = h.quality;
        }
    }
    s.stats.lastSetting = h.setting == proto::FRAME_SETTING_UNMEASURED ? -1 : h.setting;
    s.stats.lastErrorCounts =
        h.errorCentiCounts == proto::FRAME_ERROR_UNMEASURED ? -1 : h.errorCentiCounts / 100.0;
    if (!s.stats.sentAny || s.stats.lastSeqSent != h.seq) {
        s.stats.distinctSeqsSent++;
    }
    s.stats.sentAny = true;
    s.stats.lastSeqSent = h.seq;
    s.stats.bytesSent += bytes;
    s.stats.renderUs += h.renderUs;
    s.stats.encodeUs += h.encodeUs;
}

bool SessionProtocol::audit(const SessionState& s, json event) const {
    if (!mAudit) {
        return true;
    }
    event["identity"] = s.identity;
    event["peer"] = s.peer;
    event["session"] = s.auditSession;
    return mAudit->record(std::move(event)).hasValue();
}

void SessionProtocol::closed(const SessionState& s, Clock::time_point now) {
    if (auto it = mByIdentity.find(s.identity); it != mByIdentity.end()) {
        it->second.sessions--;
    }
    const double seconds = std::chrono::duration<double>(now - s.started).count();
    json line = {{"event", "close"},
                 {"duration_s", std::round(seconds * 1000) / 1000},
                 {"pairs_sent", s.stats.pairsFinal + s.stats.pairsInteractive}};
    if (!s.auditVolume.empty()) {
        line["volume"] = s.auditVolume;
    }
    audit(s, std::move(line));  // a close is not answered: a line that fails is kept and retried
}

proto::Result<std::size_t> SessionProtocol::reloadTokens() {
    if (mConfig.tokenFile.empty()) {
        return makeError(ErrorCode::NotFound, "no --token-file to re-read");
    }
    auto read = access::TokenTable::readFile(mConfig.tokenFile);
    json line = {{"event", "token_reload"}, {"result", read ? "ok" : "refused"}};
    if (read) {
        line["names"] = read->size();
        mTokens = std::move(read.value());
    } else {
        // The reason without the file's path (the server log has it): "line 3: ...".
        std::string reason = read.error().message;
        const std::string prefix = "token file " + mConfig.tokenFile + ": ";
        if (reason.rfind(prefix, 0) == 0) {
            reason.erase(0, prefix.size());
        }
        const std::string path = mConfig.tokenFile;
        for (auto at = reason.find(path); at != std::string::npos; at = reason.find(path)) {
            reason.replace(at, path.size(), "the token file");
        }
        line["reason"] = std::move(reason);
        line["names"] = mTokens.size();
    }
    if (mAudit) {
        (void)mAudit->record(std::move(line));
    }
    if (!read) {
        return read.error();
    }
    return mTokens.size();
}

proto::Result<void> SessionProtocol::reopenAuditLog() {
    if (!mAudit) {
        return {};
    }
    return mAudit->reopen();
}

bool SessionProtocol::metricsAuthorized(const std::string& authorizationHeader) const {
    return mTokens.empty() || mTokens.identityOf(bearerToken(authorizationHeader)).has_value();
}

std::string SessionProtocol::auditUnavailableReason() {
    if (!mAudit || mAudit->unavailableReason().empty()) {
        return {};
    }
    return mAudit->retry() ? std::string() : mAudit->unavailableReason();
}

std::string SessionProtocol::identityMetricsText() const {
    std::string out;
    auto series = [&](const proto::MetricSpec& m, auto valueOf) {
        out += proto::metricHead(m);
        for (const auto& [identity, counters] : mByIdentity) {
            out += std::string(m.name) + "{identity=\"" + identity + "\"} " +
                   std::to_string(valueOf(counters)) + "\n";
        }
    };
    series(proto::metric::IDENTITY_SESSIONS, [](const IdentityCounters& c) { return c.sessions; });
    series(proto::metric::IDENTITY_SESSIONS_TOTAL, [](const IdentityCounters& c) { return c.sessionsTotal; });
    series(proto::metric::IDENTITY_OPENS, [](const IdentityCounters& c) { return c.opensTotal; });
    if (mAudit) {
        out += proto::metricText(proto::metric::AUDIT_LINES, std::to_string(mAudit->linesWritten()));
        out += proto::metricText(proto::metric::AUDIT_LINES_DROPPED, std::to_string(mAudit->linesDropped()));
        out += proto::metricText(proto::metric::AUDIT_AVAILABLE,
                                 mAudit->unavailableReason().empty() ? "1" : "0");
    }
    return out;
}

std::string SessionProtocol::helloMessage() const {
    json presets = json::array();
    for (const auto& p : proto::windowPresets()) {
        json preset = {{"name", p.name}, {"level", p.level}, {"width", p.width}};
        if (p.mode) {
            preset["mode"] = *p.mode;
        }
        if (p.thicknessMm) {
            preset["thickness_mm"] = *p.thicknessMm;
        }
        presets.push_back(std::move(preset));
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
                {"volumes", mRender.volumes ? mRender.volumes() : json::array()},
                {"limits", limitsJson(mConfig)},
                {"presets", presets},
                {"encodings", encodings},
                {"defaults", defaults},
                {"quality_ladder", mConfig.qualityLadder},
                {"renderer_options", mConfig.rendererOptions},
                {"view", proto::viewToJson(proto::View::defaults())}}
        .dump();
}

namespace {

json linkJson(const SessionState& s) {
    const auto& l = s.link;
    return json{
        {"rate_bytes_per_s", l.bytesPerSecond},
        {"queued_bytes", l.queuedBytes},
        {"max_queued_bytes", l.maxQueuedBytes},
        {"queue_delay_ms", l.queueDelayMs},
        {"rtt_ms", l.rttMs},
        {"min_rtt_ms", l.minRttMs},
        {"pairs_held", l.pairsHeld},
        {"acks", l.acks},
        {"ack_delay_ms", l.ackDelayMs < 0 ? json() : json(l.ackDelayMs)},
        {"interactive_jpeg_quality", s.stats.lastJpegQuality < 0 ? json() : json(s.stats.lastJpegQuality)},
        {"final_encoding", s.stats.lastFinalEncoding < 0
                               ? json()
                               : json(std::string(proto::encodingName(
                                     static_cast<proto::Encoding>(s.stats.lastFinalEncoding))))}};
}

}  // namespace

std::string SessionProtocol::statsMessage(const SessionState& s, Clock::time_point now) const {
    const auto& st = s.stats;
    const uint64_t pairs = st.pairsFinal + st.pairsInteractive;
    // {"s2p1": 12, ...} by hello's quality_ladder names; "other" for a fixed setting not on it.
    json interactiveBySetting = json::object();
    for (std::size_t i = 0; i < st.interactiveBySetting.size(); ++i) {
        if (st.interactiveBySetting[i] == 0) {
            continue;
        }
        const bool named = i < mConfig.qualityLadder.size() && i + 1 < st.interactiveBySetting.size();
        interactiveBySetting[named ? mConfig.qualityLadder[i].value("setting", "other") : "other"] =
            st.interactiveBySetting[i];
    }
    const double uptime = std::chrono::duration<double>(now - s.started).count();
    auto meanMs = [pairs](uint64_t us) {
        return pairs ? static_cast<double>(us) / 1000.0 / static_cast<double>(pairs) : 0.0;
    };
    return json{{"type", "stats"},
                {"commands", st.commands},
                {"views", st.views},
                {"pairs_sent", pairs},
                {"pairs_final", st.pairsFinal},
                {"pairs_interactive", st.pairsInteractive},
                {"pairs_coalesced", st.views > st.distinctSeqsSent ? st.views - st.distinctSeqsSent : 0},
                {"bytes_sent", st.bytesSent},
                {"errors", st.errors},
                {"replies_dropped", st.droppedText},
                {"interactive_by_setting", interactiveBySetting},
                {"last_setting", st.lastSetting < 0 ? json() : json(st.lastSetting)},
                {"last_error_counts", st.lastErrorCounts < 0 ? json() : json(st.lastErrorCounts)},
                {"render_ms_mean", meanMs(st.renderUs)},
                {"encode_ms_mean", meanMs(st.encodeUs)},
                {"uptime_s", uptime},
                {"link", linkJson(s)}}
        .dump();
}

}  // namespace slabcast::net
