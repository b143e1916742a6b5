#include "LoadRunner.hpp"

#include <algorithm>
#include <chrono>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string_view>

#include "slabcast/connection/ClientContext.hpp"
#include "slabcast/connection/ClientTimer.hpp"
#include "slabcast/connection/ServerAddress.hpp"
#include "slabcast/connection/StreamDecoder.hpp"
#include "slabcast/connection/WebSocketConnection.hpp"
#include "slabcast/proto/FrameHeader.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/ReconnectBackoff.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::load {

namespace {

using Clock = std::chrono::steady_clock;
using connection::WebSocketConnection;
using nlohmann::json;

struct Runner;

struct Client {
    Runner* runner = nullptr;
    int index = 0;
    std::unique_ptr<connection::ClientTimer> timer;  // the next command, or the end of the drain
    // Reconnects itself after proto::ReconnectBackoff's wait, at most options.reconnects attempts a
    // loss; the attempts start afresh when a session gets its first pair (connectionWorked).
    std::unique_ptr<WebSocketConnection> socket;
    enum class Phase {
        Connecting,
        Hello,
        Opening,
        Running,
        Draining,
        Reconnecting,
        Done
    } phase = Phase::Connecting;
    std::string volume;  // empty until known (from --volume, or the first hello)
    long startIndex = 0;
    uint32_t lastSent = 0;
    Clock::time_point started{};
    Clock::time_point scheduleOrigin{};  // command n is due at scheduleOrigin + n / rate
    Clock::time_point lastPairAt{};
    Clock::time_point drainUntil{};
    std::deque<std::pair<uint32_t, Clock::time_point>> pending;  // commands no pair has reflected yet
    std::optional<uint32_t> lastPairSeq;
    std::optional<uint32_t> lastDistinctSeq;
    bool finalForLast = false;
    json openedView;  // the session's full view from its opened message: saved pairs' views start here
    double previousRenderMs = 0;  // the render time in the last pair's header
    bool everOpened = false;      // a session of this client got its first pair
    int connections = 0;          // websockets established, the first one included
    bool commandsDone = false;    // every command was sent; waiting for the last one's final pair
    bool statsAsked = false;      // the last final pair came; waiting for the session's stats reply
    // An established connection was lost then, and no pair has come since (a first connection that
    // never opened is no outage).
    std::optional<Clock::time_point> lostAt;
    // The session's h264 stream, decoded to check that every frame decodes (reset at each connection).
    connection::StreamDecoder video;
    ClientResult result;
};

struct Runner {
    LoadOptions options;
    // Before the clients: their timers and connections go first.
    std::unique_ptr<connection::ClientContext> context;
    std::vector<std::unique_ptr<Client>> clients;
    int done = 0;
    std::string volume;
    // (volume, script index, final, encoding, quality setting, JPEG quality) -> hash of both payloads:
    // every client must get the same bytes, from whichever server. (The JPEG quality is per session:
    // the server lowers it to fit a slow client's link.)
    std::map<std::tuple<std::string, long, bool, int, int, int>, std::size_t> contentByState;
    nlohmann::json qualityLadder = nlohmann::json::array();  // hello's: interactive pairs' sizes by step
    std::map<std::pair<bool, int>, std::pair<int, int>> savedBySetting;  // (final, setting) -> seen, saved
    Clock::time_point runStart{};
};

void finish(Client& c) {
    if (c.phase == Client::Phase::Done) {
        return;
    }
    c.phase = Client::Phase::Done;
    // Rates are over the time pairs were arriving: from the first command to the last pair, not the
    // idle end of the drain.
    if (c.lastPairAt < c.started) {
        c.lastPairAt = c.started;  // no pair came
    }
    c.result.seconds = std::chrono::duration<double>(c.lastPairAt - c.started).count();
    c.result.startS = std::chrono::duration<double>(c.started - c.runner->runStart).count();
    c.result.endS = std::chrono::duration<double>(c.lastPairAt - c.runner->runStart).count();
    c.result.unanswered = c.pending.size();
    c.runner->done++;
    c.timer->cancel();
    c.socket->close();
}

void send(Client& c, std::string text) {
    c.socket->sendText(std::move(text));
}

void tick(Client& c);

std::chrono::microseconds microsecondsOf(double s) {
    return std::chrono::microseconds(static_cast<int64_t>(s * 1e6));
}

// The last command's final pair came: ask the session for its stats, for the server's estimate of
// the link (what share of it the run used), and finish on the reply (onText), or when the drain
// time runs out without one (a server whose stats the reply is lost to still gives a report).
void askStatsThenFinish(Client& c) {
    if (c.statsAsked) {
        return;
    }
    c.statsAsked = true;
    send(c, json{{"type", "stats"}}.dump());
    c.timer->start(microsecondsOf(c.runner->options.drainS), [&c] { tick(c); });
}

void scheduleNext(Client& c) {
    const LoadOptions& o = c.runner->options;
    const auto now = Clock::now();
    const bool countDone = o.maxCommands > 0 && static_cast<long>(c.lastSent) >= o.maxCommands;
    const bool timeDone = now - c.scheduleOrigin >= std::chrono::duration<double>(o.durationS);
    if (countDone || timeDone) {
        c.phase = Client::Phase::Draining;
        c.commandsDone = true;
        c.drainUntil =
            now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.drainS));
        if (c.pending.empty() && c.finalForLast) {
            askStatsThenFinish(c);
            return;
        }
        c.timer->start(microsecondsOf(o.drainS), [&c] { tick(c); });
        return;
    }
    // Drift-free: command n goes out at started + n / rate.
    const auto due = c.scheduleOrigin +
                     std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(static_cast<double>(c.lastSent) / o.commandsPerS));
    const auto waitUs = std::chrono::duration_cast<std::chrono::microseconds>(due - now).count();
    c.timer->start(std::chrono::microseconds(waitUs), [&c] { tick(c); });
}

void tick(Client& c) {
    if (c.phase == Client::Phase::Draining) {
        finish(c);  // the drain time is over
        return;
    }
    if (c.phase != Client::Phase::Running) {
        return;
    }
    const uint32_t seq = ++c.lastSent;
    c.finalForLast = false;
    json view = scriptView(c.runner->options.script, c.startIndex + seq);
    send(c, json{{"type", "view"}, {"seq", seq}, {"view", std::move(view)}}.dump());
    c.pending.emplace_back(seq, Clock::now());
    c.result.commandsSent++;
    scheduleNext(c);
}

// Saves every 5th pair of each (final, setting), at most savePairsPerSetting of each, with the full
// view it shows: the opened view with the script's patch for its seq.
void savePair(Client& c, const proto::DecodedFrame& frame) {
    Runner& r = *c.runner;
    const proto::FrameHeader& h = frame.header;
    if (r.options.savePairsDir.empty() || c.openedView.is_null()) {
        return;
    }
    auto& [seen, saved] = r.savedBySetting[{h.isFinal(), static_cast<int>(h.setting)}];
    if (seen++ % 5 != 0 || saved >= r.options.savePairsPerSetting) {
        return;
    }
    proto::View view;
    if (!proto::applyViewPatch(view, c.openedView) ||
        !proto::applyViewPatch(view, scriptView(r.options.script, c.startIndex + static_cast<long>(h.seq)))) {
        return;
    }
    ++saved;
    const std::string stem = "pair-" + std::to_string(c.index) + "-" + std::to_string(h.seq) +
                             (h.isFinal() ? "-final" : "-s" + std::to_string(h.setting));
    const std::filesystem::path dir(r.options.savePairsDir);
    auto write = [&](const std::string& name, const void* data, std::size_t size) {
        std::ofstream out(dir / name, std::ios::binary);
        out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    };
    write(stem + "-left.bin", frame.left.data(), frame.left.size());
    write(stem + "-right.bin", frame.right.data(), frame.right.size());
    const json meta = {
        {"volume", c.volume},
        {"seq", h.seq},
        {"final", h.isFinal()},
        {"setting", h.setting == proto::FRAME_SETTING_UNMEASURED ? json() : json(h.setting)},
        {"reported_error_counts",
         h.errorCentiCounts == proto::FRAME_ERROR_UNMEASURED ? json() : json(h.errorCentiCounts / 100.0)},
        {"encoding", std::string(proto::encodingName(h.encoding))},
        {"width", h.width},
        {"height", h.height},
        {"bits", h.bits},
        {"mono", (h.flags & proto::FRAME_MONO) != 0},
        {"view", proto::viewToJson(view)},
        {"left", stem + "-left.bin"},
        {"right", stem + "-right.bin"}};
    const std::string text = meta.dump(2);
    write(stem + ".json", text.data(), text.size());
}

void afterPair(Client& c, const proto::FrameHeader& h, Clock::time_point now);

void onPair(Client& c, std::span<const uint8_t> message) {
    const auto now = Clock::now();
    auto frame = proto::decodeFrame(message);
    c.lastPairAt = now;
    c.result.pairs++;
    c.result.bytes += message.size();
    auto wrong = [&](const std::string& why) {
        c.result.wrongPairs++;
        if (c.result.errorSamples.size() < 5) {
            c.result.errorSamples.push_back("wrong pair: " + why);
        }
    };
    if (!frame) {
        wrong(frame.error().message);
        return;
    }
    const proto::FrameHeader& h = frame->header;
    (h.isFinal() ? c.result.pairsFinal : c.result.pairsInteractive)++;
    (h.isFinal() ? c.result.bytesFinal : c.result.bytesInteractive) += message.size();
    c.result.renderMsSum += h.renderUs / 1000.0;
    c.result.encodeMsSum += h.encodeUs / 1000.0;
    if (h.seq > c.lastSent) {
        wrong("seq " + std::to_string(h.seq) + " was never sent (last " + std::to_string(c.lastSent) + ")");
        return;
    }
    if (c.lastPairSeq && h.seq < *c.lastPairSeq) {
        wrong("seq " + std::to_string(h.seq) + " after " + std::to_string(*c.lastPairSeq));
    }
    c.lastPairSeq = h.seq;
    const auto& s = c.runner->options.script;
    // An interactive pair's size: its quality ladder step's scale (adaptive or fixed), else the asked one.
    // A refined step keeps the view's size (its scale is its coarse grid's: render/QualitySetting.hpp).
    const json& ladder = c.runner->qualityLadder;
    const bool onLadder = h.setting != proto::FRAME_SETTING_UNMEASURED && h.setting < ladder.size();
    // An h264 frame is always the view's size (the server upscales a smaller step: SessionVideo).
    const int scale = h.isFinal() || h.encoding == proto::Encoding::H264 ? 1
                      : onLadder
                          ? (ladder[h.setting].value("refine_counts", 0) > 0
                                 ? 1
                                 : ladder[h.setting].value("scale", c.runner->options.interactiveScale))
                      : c.runner->options.interactiveRefined ? 1
                                                             : c.runner->options.interactiveScale;
    const auto wantW = static_cast<uint32_t>(std::max(1, s.width / scale));
    const auto wantH = static_cast<uint32_t>(std::max(1, s.height / scale));
    if (h.width != wantW || h.height != wantH) {
        wrong("size " + std::to_string(h.width) + "x" + std::to_string(h.height) + ", expected " +
              std::to_string(wantW) + "x" + std::to_string(wantH));
    }
    // An h264 frame depends on its session's stream, so its bytes are not comparable across clients:
    // it must decode (the lossless finals of the same state are still compared byte for byte).
    if (h.encoding == proto::Encoding::H264) {
        if (auto decoded = c.video.decode(message); !decoded) {
            wrong("seq " + std::to_string(h.seq) + ": " + decoded.error().message);
            if (auto request = c.video.keyframeRequest(now)) {
                send(c, *request);
            }
        }
        savePair(c, *frame);
        return afterPair(c, h, now);
    }
    // Same script index, same quality and encoding: the same bytes for every client.
    const std::string_view both(reinterpret_cast<const char*>(frame->left.data()),
                                frame->left.size() + frame->right.size());
    const std::size_t hash = std::hash<std::string_view>{}(both);
    const auto key = std::make_tuple(c.volume, c.startIndex + static_cast<long>(h.seq), h.isFinal(),
                                     static_cast<int>(h.encoding), static_cast<int>(h.setting),
                                     static_cast<int>(h.quality));
    const auto [it, inserted] = c.runner->contentByState.emplace(key, hash);
    if (!inserted) {
        c.result.comparedPairs++;
        if (it->second != hash) {
            wrong("content of seq " + std::to_string(h.seq) +
                  " differs from another client's pair of the same state");
        }
    }
    savePair(c, *frame);
    afterPair(c, h, now);
}

// What every pair that arrived in order tells: distinct seqs, latencies, the final of the last command.
void afterPair(Client& c, const proto::FrameHeader& h, Clock::time_point now) {
    if (!c.lastDistinctSeq || *c.lastDistinctSeq != h.seq) {
        c.lastDistinctSeq = h.seq;
        if (h.seq > 0) {
            c.result.distinctSeqs++;
        }
    }
    // A command waits at worst for the render in progress when it came (for one client, the render
    // of the pair before this one) and for its own; the rest of its latency is the streaming's.
    const double ownRenderMs = h.renderUs / 1000.0;
    while (!c.pending.empty() && c.pending.front().first <= h.seq) {
        const double latency =
            std::chrono::duration<double, std::milli>(now - c.pending.front().second).count();
        c.result.latenciesMs.push_back(latency);
        c.result.beyondTwoRendersMs.push_back(latency - ownRenderMs - c.previousRenderMs);
        c.pending.pop_front();
    }
    c.previousRenderMs = ownRenderMs;
    if (h.isFinal() && h.seq == c.lastSent) {
        c.finalForLast = true;
    }
    if (c.phase == Client::Phase::Opening) {
        // A session got its first pair: the connection works, so the next loss starts afresh.
        c.socket->connectionWorked();
        if (c.lostAt) {  // a reopened session: the outage ends here
            c.result.outagesMs.push_back(std::chrono::duration<double, std::milli>(now - *c.lostAt).count());
            c.lostAt.reset();
        }
        if (!c.everOpened) {
            c.everOpened = true;
            c.phase = Client::Phase::Running;
            c.started = c.scheduleOrigin = c.lastPairAt = now;
            scheduleNext(c);
        } else {
            // The schedule resumes where it stopped, so the commands due during the outage are not sent
            // in a burst, and the run lasts that much longer.
            if (c.commandsDone) {
                c.phase = Client::Phase::Draining;
                if (c.pending.empty() && c.finalForLast) {
                    askStatsThenFinish(c);
                } else {
                    c.timer->start(microsecondsOf(c.runner->options.drainS), [&c] { tick(c); });
                }
            } else {
                c.phase = Client::Phase::Running;
                c.scheduleOrigin =
                    now - std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                              static_cast<double>(c.lastSent) / c.runner->options.commandsPerS));
                scheduleNext(c);
            }
        }
    } else if (c.phase == Client::Phase::Draining && c.pending.empty() && c.finalForLast) {
        askStatsThenFinish(c);
    }
}

void onText(Client& c, const std::string& text) {
    json m;
    try {
        m = json::parse(text);
    } catch (const json::exception&) {
        c.result.errors++;
        return;
    }
    const std::string type = m.value("type", "");
    if (type == "hello" && c.phase == Client::Phase::Hello) {
        Runner& r = *c.runner;
        if (r.options.interactiveScale == 0) {
            r.options.interactiveScale = m.value(json::json_pointer("/defaults/interactive_scale"), 1);
        }
        r.options.interactiveRefined =
            r.options.settings.value("interactive_refine_counts",
                                     m.value(json::json_pointer("/defaults/interactive_refine_counts"), 0)) >
            0;
        if (m.contains("quality_ladder") && m["quality_ladder"].is_array()) {
            r.qualityLadder = m["quality_ladder"];
        }
        if (r.volume.empty() && !m["volumes"].empty()) {
            r.volume = m["volumes"][0].value("id", "");
        }
        if (c.volume.empty()) {
            c.volume = r.volume;
            c.result.volume = c.volume;
        }
        if (!r.options.settings.empty()) {
            json s = r.options.settings;
            s["type"] = "settings";
            send(c, s.dump());
        }
        // A reopened session starts at the state of the last command sent, with its seq, so its first
        // pair answers every command still pending and is checked like any other.
        json open = {{"type", "open"},
                     {"volume", c.volume},
                     {"view", scriptView(r.options.script, c.startIndex + c.lastSent)}};
        if (c.everOpened) {
            open["seq"] = c.lastSent;
        }
        send(c, open.dump());
        c.phase = Client::Phase::Opening;
    } else if (type == "opened" && m.contains("view") && m["view"].is_object()) {
        c.openedView = m["view"];
    } else if (type == "stats" && c.statsAsked && c.phase == Client::Phase::Draining) {
        // A server without congestion control has no link object: the report says so.
        if (m.contains("link") && m["link"].is_object()) {
            c.result.linkReported = true;
            c.result.linkBytesPerS = m["link"].value("rate_bytes_per_s", 0.0);
        }
        finish(c);
    } else if (type == "error") {
        c.result.errors++;
        if (c.result.errorSamples.size() < 5) {
            c.result.errorSamples.push_back(text);
        }
        if (c.phase == Client::Phase::Opening) {
            finish(c);
        }
    }
}

// /stream, with ?token= and ?volume= when known (the volume so that a router can place the session).
std::string streamPath(const LoadOptions& o, const std::string& volume) {
    const proto::Endpoint& e = proto::endpoint();
    std::string path = e.path;
    if (!o.token.empty()) {
        path = connection::pathWithQuery(path, e.tokenQueryParameter, o.token);
    }
    if (!volume.empty()) {
        path = connection::pathWithVolume(path, volume);
    }
    return path;
}

// The connection failed or closed. While attempts are left the connection reopens itself after the
// back-off (the next attempt's path names the volume, known by now); else the client is done (a
// failure). A session being drained reopens too: it still owes the last final pair.
void lost(Client& c, const WebSocketConnection::Loss& loss) {
    if (c.phase == Client::Phase::Done) {
        return;
    }
    if (!loss.retrying) {
        c.result.failure = loss.failedToConnect ? loss.why : "closed by the server";
        finish(c);
        return;
    }
    if (!c.lostAt && c.connections > 0) {
        c.lostAt = Clock::now();
    }
    c.phase = Client::Phase::Reconnecting;
    c.statsAsked = false;  // a stats request the lost session did not answer is asked again
    c.timer->cancel();     // no commands (nor the drain's end) until the session is reopened
    c.socket->setPath(streamPath(c.runner->options, c.volume));
}

void opened(Client& c) {
    c.result.connected = true;
    c.phase = Client::Phase::Hello;
    c.video.reset();
    if (c.connections++ > 0) {
        c.result.reconnects++;
    }
}

void globalTimeout(Runner& runner) {
    for (auto& c : runner.clients) {
        if (c->phase != Client::Phase::Done) {
            if (c->result.failure.empty()) {
                c->result.failure = "did not finish in time";
            }
            finish(*c);
        }
    }
}

}  // namespace

proto::Result<LoadReport> runLoad(const LoadOptions& options) {
    Runner runner;
    runner.options = options;
    connection::ClientContext::logErrorsOnly();
    // lws reads the socket in chunks of this size (4 KiB by default): 128 reads a 512 KiB pair.
    auto context = connection::ClientContext::create({.serviceBufferBytes = 256 * 1024});
    if (!context) {
        return context.error();
    }
    runner.context = std::move(context.value());
    runner.runStart = Clock::now();
    for (int i = 0; i < options.clients; ++i) {
        auto c = std::make_unique<Client>();
        c->runner = &runner;
        c->index = i;
        c->result.client = i;
        c->startIndex = options.firstIndex + static_cast<long>(i) * options.stagger;
        c->started = c->scheduleOrigin = Clock::now();
        if (!options.volumes.empty()) {
            c->volume = options.volumes[static_cast<std::size_t>(i) % options.volumes.size()];
            c->result.volume = c->volume;
        }
        c->timer = std::make_unique<connection::ClientTimer>(*runner.context);
        WebSocketConnection::Options o;
        o.host = options.host;
        o.port = options.port;
        o.path = streamPath(options, c->volume);
        o.reconnect.attempts = std::max(0, options.reconnects);
        o.reconnect.resetWhenOpened = false;  // a connection works once its session has a pair
        Client& client = *c;
        WebSocketConnection::Handler h;
        h.opened = [&client] { opened(client); };
        h.text = [&client](std::string_view text) { onText(client, std::string(text)); };
        h.binary = [&client](std::span<const uint8_t> message) { onPair(client, message); };
        h.lost = [&client](const WebSocketConnection::Loss& loss) { lost(client, loss); };
        c->socket = std::make_unique<WebSocketConnection>(*runner.context, std::move(o), std::move(h));
        runner.clients.push_back(std::move(c));
        runner.clients.back()->socket->open();
    }
    // Each loss may add its attempts' back-off and connection time to the run (the schedule resumes
    // after an outage): the watchdog allows for every attempt of one loss.
    double reconnectBudgetS = 0;
    proto::ReconnectBackoff budget;
    for (int i = 0; i < options.reconnects; ++i) {
        reconnectBudgetS += std::chrono::duration<double>(budget.next()).count() + options.connectTimeoutS;
    }
    {
        connection::ClientTimer watchdog(*runner.context);
        watchdog.start(microsecondsOf(options.connectTimeoutS + options.durationS + options.drainS +
                                      reconnectBudgetS + 10),
                       [&runner] { globalTimeout(runner); });
        while (runner.done < options.clients) {
            if (runner.context->service() < 0) {
                break;
            }
        }
    }
    // Closes the connections (after their timers and handlers are gone).
    for (auto& c : runner.clients) {
        c->timer.reset();
        c->socket.reset();
    }
    runner.context.reset();

    // The total rate is over the union of the clients' windows (they start one after another), so
    // that pairs are not counted over a shorter time than they took.
    LoadReport report;
    double first = 1e300;
    double last = 0;
    for (auto& c : runner.clients) {
        if (c->result.connected && c->result.pairs > 0) {
            first = std::min(first, c->result.startS);
            last = std::max(last, c->result.endS);
        }
        report.clients.push_back(std::move(c->result));
    }
    report.wallSeconds = last > first ? last - first : 0;
    return report;
}

std::vector<json> scriptedViews(const LoadOptions& options) {
    // As scheduleNext sends them: command n (from 1) at n / rate, while the duration lasts.
    long perClient = static_cast<long>(options.commandsPerS * options.durationS) + 1;
    if (options.maxCommands > 0) {
        perClient = std::min(perClient, options.maxCommands);
    }
    std::vector<json> views;
    views.reserve(static_cast<std::size_t>(perClient) * static_cast<std::size_t>(options.clients));
    for (long seq = 1; seq <= perClient; ++seq) {
        for (int k = 0; k < options.clients; ++k) {
            views.push_back(scriptView(options.script,
                                       options.firstIndex + static_cast<long>(k) * options.stagger + seq));
        }
    }
    return views;
}

}  // namespace slabcast::load
