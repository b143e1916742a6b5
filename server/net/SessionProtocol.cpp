#include "net/SessionProtocol.hpp"

#include <algorithm>

#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::net {

using nlohmann::json;
using proto::ErrorCode;
using proto::makeError;

namespace {

bool equalConstantTime(const std::string& a, const std::string& b) {
    unsigned char diff = a.size() == b.size() ? 0 : 1;
    for (std::size_t i = 0; i < a.size(); ++i) {
        diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
    }
    return diff == 0;
}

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
      mOpensByVolume(catalog.entries().size(), 0) {}

std::string SessionProtocol::presentedToken(const Handshake& handshake) {
    if (!handshake.tokenArgument.empty()) {
        return handshake.tokenArgument;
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

std::optional<SessionProtocol::Refusal> SessionProtocol::admit(const Handshake& handshake, int openSessions,
                                                               const std::string& notReadyReason) {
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
    if (!mConfig.token.empty()) {
        const std::string presented = presentedToken(handshake);
        if (!equalConstantTime(presented, mConfig.token)) {
            return refuse(401, presented.empty() ? "no token" : "wrong token");
        }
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

void SessionProtocol::start(SessionState& s, uint64_t id, std::string urlVolume,
                            Clock::time_point now) const {
    s.id = id;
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
    const bool view = parsed && parsed.value().type == "view";
    if (!view && !takeCommandToken(s, now)) {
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
    }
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
        queueError(s,
                   makeError(ErrorCode::UnknownVolume,
                             "open.volume must be a catalogue id (" + ids + "), got " +
                                 shown.dump(-1, ' ', false, json::error_handler_t::replace)),
                   seq);
        return;
    }
    if (!s.urlVolume.empty() && id != s.urlVolume) {
        // The router placed this session by the URL's volume; another would defeat it.
        queueError(s,
                   makeError(ErrorCode::UnknownVolume,
                             "open.volume must be the volume the URL named (" + s.urlVolume + "), got " + id),
                   seq);
        return;
    }
    if (m.body.contains("view")) {
        proto::View updated = s.request.view;
        if (auto r = applyViewChecked(updated, m); !r) {
            queueError(s, r.error(), seq);
            return;
        }
        s.request.view = updated;
    }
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
    json reply = session::settingsToJson(s.request.settings);
    reply["type"] = "settings";
    queueText(s, reply.dump());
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

void SessionProtocol::pairSent(SessionState& s, const proto::FrameHeader& h, std::size_t bytes) const {
    mMetrics.bytesSent += bytes;
    (h.isFinal() ? mMetrics.pairsFinal : mMetrics.pairsInteractive)++;
    (h.isFinal() ? s.stats.pairsFinal : s.stats.pairsInteractive)++;
    if (!h.isFinal()) {
        const std::size_t slot = std::min<std::size_t>(h.setting, session::ServerMetrics::MAX_LADDER_STEPS);
        mMetrics.interactiveBySetting[slot]++;
        s.stats.interactiveBySetting[std::min<std::size_t>(slot, s.stats.interactiveBySetting.size() - 1)]++;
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

std::string SessionProtocol::helloMessage() const {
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
                {"volumes", mRender.volumes ? mRender.volumes() : json::array()},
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
                {"uptime_s", uptime}}
        .dump();
}

}  // namespace slabcast::net
