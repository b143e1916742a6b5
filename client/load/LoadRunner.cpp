#include "LoadRunner.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string_view>

#include <libwebsockets.h>

#include "slabcast/proto/FrameHeader.hpp"

namespace slabcast::load {

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

struct Runner;

struct Client {
    lws_sorted_usec_list_t sul;  // first: lws_container_of needs no offset games
    Runner* runner = nullptr;
    int index = 0;
    lws* wsi = nullptr;
    enum class Phase { Connecting, Hello, Opening, Running, Draining, Done } phase = Phase::Connecting;
    std::deque<std::string> outbox;
    std::vector<unsigned char> rx;
    std::vector<unsigned char> writeBuffer;
    long startIndex = 0;
    uint32_t lastSent = 0;
    Clock::time_point started{};
    Clock::time_point lastPairAt{};
    Clock::time_point drainUntil{};
    std::deque<std::pair<uint32_t, Clock::time_point>> pending;  // commands no pair has reflected yet
    std::optional<uint32_t> lastPairSeq;
    std::optional<uint32_t> lastDistinctSeq;
    bool finalForLast = false;
    double previousRenderMs = 0;  // the render time in the last pair's header
    ClientResult result;
};

struct Runner {
    LoadOptions options;
    lws_context* context = nullptr;
    std::vector<std::unique_ptr<Client>> clients;
    int done = 0;
    std::string volume;
    // (script index, final, encoding) -> hash of both payloads: every client must get the same bytes.
    std::map<std::tuple<long, bool, int>, std::size_t> contentByState;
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
    lws_sul_cancel(&c.sul);
    if (c.wsi) {
        lws_callback_on_writable(c.wsi);  // WRITEABLE in Done closes it
    }
}

void send(Client& c, std::string text) {
    c.outbox.push_back(std::move(text));
    if (c.wsi) {
        lws_callback_on_writable(c.wsi);
    }
}

void tick(lws_sorted_usec_list_t* sul);

void scheduleNext(Client& c) {
    const LoadOptions& o = c.runner->options;
    const auto now = Clock::now();
    const bool countDone = o.maxCommands > 0 && static_cast<long>(c.lastSent) >= o.maxCommands;
    const bool timeDone = now - c.started >= std::chrono::duration<double>(o.durationS);
    if (countDone || timeDone) {
        c.phase = Client::Phase::Draining;
        c.drainUntil =
            now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.drainS));
        if (c.pending.empty() && c.finalForLast) {
            finish(c);
            return;
        }
        lws_sul_schedule(c.runner->context, 0, &c.sul, tick, static_cast<lws_usec_t>(o.drainS * 1e6));
        return;
    }
    // Drift-free: command n goes out at started + n / rate.
    const auto due = c.started + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                     static_cast<double>(c.lastSent) / o.commandsPerS));
    const auto waitUs = std::chrono::duration_cast<std::chrono::microseconds>(due - now).count();
    lws_sul_schedule(c.runner->context, 0, &c.sul, tick, waitUs > 0 ? waitUs : 1);
}

void tick(lws_sorted_usec_list_t* sul) {
    Client& c = *lws_container_of(sul, Client, sul);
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
    const int scale = h.isFinal() ? 1 : c.runner->options.interactiveScale;
    const auto wantW = static_cast<uint32_t>(std::max(1, s.width / scale));
    const auto wantH = static_cast<uint32_t>(std::max(1, s.height / scale));
    if (h.width != wantW || h.height != wantH) {
        wrong("size " + std::to_string(h.width) + "x" + std::to_string(h.height) + ", expected " +
              std::to_string(wantW) + "x" + std::to_string(wantH));
    }
    // Same script index, same quality and encoding: the same bytes for every client.
    const std::string_view both(reinterpret_cast<const char*>(frame->left.data()),
                                frame->left.size() + frame->right.size());
    const std::size_t hash = std::hash<std::string_view>{}(both);
    const auto key =
        std::make_tuple(c.startIndex + static_cast<long>(h.seq), h.isFinal(), static_cast<int>(h.encoding));
    const auto [it, inserted] = c.runner->contentByState.emplace(key, hash);
    if (!inserted && it->second != hash) {
        wrong("content of seq " + std::to_string(h.seq) +
              " differs from another client's pair of the same state");
    }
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
        c.phase = Client::Phase::Running;
        c.started = c.lastPairAt = now;
        scheduleNext(c);
    } else if (c.phase == Client::Phase::Draining && c.pending.empty() && c.finalForLast) {
        finish(c);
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
        if (r.volume.empty() && !m["volumes"].empty()) {
            r.volume = m["volumes"][0].value("id", "");
        }
        if (!r.options.settings.empty()) {
            json s = r.options.settings;
            s["type"] = "settings";
            send(c, s.dump());
        }
        send(
            c,
            json{{"type", "open"}, {"volume", r.volume}, {"view", scriptView(r.options.script, c.startIndex)}}
                .dump());
        c.phase = Client::Phase::Opening;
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

int callback(lws* wsi, lws_callback_reasons reason, void* user, void* in, size_t len) {
    auto* c = static_cast<Client*>(user);
    switch (reason) {
        case LWS_CALLBACK_CLIENT_ESTABLISHED:
            c->result.connected = true;
            c->phase = Client::Phase::Hello;
            return 0;
        case LWS_CALLBACK_CLIENT_CONNECTION_ERROR:
            if (c) {
                c->result.failure = in ? std::string(static_cast<const char*>(in), len) : "connection error";
                c->wsi = nullptr;
                finish(*c);
            }
            return 0;
        case LWS_CALLBACK_CLIENT_CLOSED:
            if (c) {
                c->wsi = nullptr;
                if (c->phase != Client::Phase::Done) {
                    c->result.failure = "closed by the server";
                    finish(*c);
                }
            }
            return 0;
        case LWS_CALLBACK_CLIENT_RECEIVE: {
            if (lws_is_first_fragment(wsi)) {
                c->rx.clear();
            }
            const auto* p = static_cast<const unsigned char*>(in);
            c->rx.insert(c->rx.end(), p, p + len);
            if (lws_is_final_fragment(wsi)) {
                if (lws_frame_is_binary(wsi)) {
                    onPair(*c, c->rx);
                } else {
                    onText(*c, std::string(c->rx.begin(), c->rx.end()));
                }
            }
            return 0;
        }
        case LWS_CALLBACK_CLIENT_WRITEABLE: {
            if (c->phase == Client::Phase::Done) {
                return -1;
            }
            if (c->outbox.empty()) {
                return 0;
            }
            // The size is taken before pop_front destroys the message (ASan: heap-use-after-free).
            const std::string& text = c->outbox.front();
            const std::size_t bytes = text.size();
            c->writeBuffer.resize(LWS_PRE + bytes);
            std::memcpy(c->writeBuffer.data() + LWS_PRE, text.data(), bytes);
            const int n = lws_write(wsi, c->writeBuffer.data() + LWS_PRE, bytes, LWS_WRITE_TEXT);
            c->outbox.pop_front();
            if (n < static_cast<int>(bytes)) {
                return -1;
            }
            if (!c->outbox.empty()) {
                lws_callback_on_writable(wsi);
            }
            return 0;
        }
        default:
            return 0;
    }
}

const lws_protocols PROTOCOLS[] = {
    {"slabcast", callback, 0, 65536, 0, nullptr, 0},
    {nullptr, nullptr, 0, 0, 0, nullptr, 0},
};

void globalTimeout(lws_sorted_usec_list_t* sul);

struct Watchdog {
    lws_sorted_usec_list_t sul;
    Runner* runner = nullptr;
};

void globalTimeout(lws_sorted_usec_list_t* sul) {
    Watchdog& w = *lws_container_of(sul, Watchdog, sul);
    for (auto& c : w.runner->clients) {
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
    runner.volume = options.volume;
    lws_set_log_level(LLL_ERR, nullptr);
    lws_context_creation_info info;
    std::memset(&info, 0, sizeof info);
    info.port = CONTEXT_PORT_NO_LISTEN;
    info.protocols = PROTOCOLS;
    // lws reads the socket in chunks of this size (4 KiB by default): 128 reads a 512 KiB pair.
    info.pt_serv_buf_size = 256 * 1024;
    runner.context = lws_create_context(&info);
    if (!runner.context) {
        return proto::makeError(proto::ErrorCode::Internal, "lws_create_context failed");
    }
    std::string path = "/stream";
    if (!options.token.empty()) {
        path += "?token=" + options.token;
    }
    runner.runStart = Clock::now();
    for (int i = 0; i < options.clients; ++i) {
        auto c = std::make_unique<Client>();
        std::memset(&c->sul, 0, sizeof c->sul);
        c->runner = &runner;
        c->index = i;
        c->result.client = i;
        c->startIndex = static_cast<long>(i) * options.stagger;
        c->started = Clock::now();
        lws_client_connect_info ci;
        std::memset(&ci, 0, sizeof ci);
        ci.context = runner.context;
        ci.address = options.host.c_str();
        ci.port = options.port;
        ci.path = path.c_str();
        ci.host = options.host.c_str();
        ci.protocol = "slabcast";
        ci.local_protocol_name = "slabcast";
        ci.userdata = c.get();
        ci.pwsi = &c->wsi;
        Client* raw = c.get();
        runner.clients.push_back(std::move(c));
        if (!lws_client_connect_via_info(&ci)) {
            raw->result.failure = "lws_client_connect_via_info failed";
            finish(*raw);
        }
    }
    Watchdog watchdog;
    std::memset(&watchdog.sul, 0, sizeof watchdog.sul);
    watchdog.runner = &runner;
    lws_sul_schedule(
        runner.context, 0, &watchdog.sul, globalTimeout,
        static_cast<lws_usec_t>((options.connectTimeoutS + options.durationS + options.drainS + 10) * 1e6));
    while (runner.done < options.clients) {
        if (lws_service(runner.context, 0) < 0) {
            break;
        }
    }
    lws_sul_cancel(&watchdog.sul);
    lws_context_destroy(runner.context);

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
            views.push_back(scriptView(options.script, static_cast<long>(k) * options.stagger + seq));
        }
    }
    return views;
}

}  // namespace slabcast::load
