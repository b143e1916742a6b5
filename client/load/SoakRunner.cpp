#include "SoakRunner.hpp"

#include <atomic>
#include <chrono>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "MetricsScrape.hpp"
#include "RawWebSocket.hpp"
#include "slabcast/proto/FrameHeader.hpp"

namespace slabcast::load {

namespace {

using Clock = std::chrono::steady_clock;
constexpr int IO_TIMEOUT_MS = 2000;
constexpr std::size_t MAX_PROBLEMS = 8;

double secondsSince(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

// The soak's shared tallies; the misbehaver thread and the caller's thread both write.
struct Tally {
    std::mutex mutex;
    std::vector<std::pair<std::string, uint64_t>> episodes;
    uint64_t slowReaderPairs = 0;
    uint64_t slowReaderTorn = 0;
    std::vector<std::string> problems;

    void episode(const std::string& kind) {
        std::lock_guard lock(mutex);
        for (auto& [name, count] : episodes) {
            if (name == kind) {
                ++count;
                return;
            }
        }
        episodes.emplace_back(kind, 1);
    }
    void problem(const std::string& what) {
        std::lock_guard lock(mutex);
        if (problems.size() < MAX_PROBLEMS) {
            problems.push_back(what);
        }
    }
};

double residentMb(const SoakOptions& o, bool& ok) {
    ok = false;
    if (o.serverPid > 0) {
        std::ifstream status("/proc/" + std::to_string(o.serverPid) + "/status");
        std::string key;
        while (status >> key) {
            if (key == "VmRSS:") {
                double kb = 0;
                status >> kb;
                ok = true;
                return kb / 1024.0;
            }
            status.ignore(1 << 12, '\n');
        }
        return 0;
    }
    auto metrics = scrapeMetrics(o.load.host, o.load.port);
    if (!metrics) {
        return 0;
    }
    const auto it = metrics->find("process_resident_memory_bytes");
    ok = it != metrics->end();
    return ok ? it->second / (1024.0 * 1024.0) : 0;
}

// The misbehaving clients, one episode at a time, until told to stop.
class Misbehavers {
  public:
    Misbehavers(const SoakOptions& o, Tally& tally, std::atomic<bool>& stop)
        : mO(o), mTally(tally), mStop(stop) {}

    void run() {
        using Episode = void (Misbehavers::*)();
        const std::pair<const char*, Episode> kinds[] = {
            {"slow reader", &Misbehavers::slowReader},
            {"never reads", &Misbehavers::neverReads},
            {"garbage", &Misbehavers::garbage},
            {"oversized frame", &Misbehavers::oversized},
            {"fragmented frames", &Misbehavers::fragmented},
            {"vanishes mid-pair", &Misbehavers::vanishes},
            {"half-open", &Misbehavers::halfOpen},
        };
        for (std::size_t n = 0; !mStop.load(); ++n) {
            const auto& [name, episode] = kinds[n % std::size(kinds)];
            (this->*episode)();
            mTally.episode(name);
        }
    }

  private:
    // Connects, upgrades, reads hello and opens the volume; false (and the socket closed) otherwise.
    bool open(RawWebSocket& ws, int receiveBufferBytes = 0) {
        if (!ws.connect(mO.load.host, mO.load.port, IO_TIMEOUT_MS, receiveBufferBytes) ||
            !ws.handshake(mO.load.host, mO.load.port, mO.load.token)) {
            ws.close();
            return false;
        }
        auto hello = ws.readMessage();
        if (!hello || hello->opcode != RawWebSocket::Text) {
            ws.close();
            return false;
        }
        // The soak's misbehaving clients all open the first listed volume (or the catalogue's first).
        std::string volume = mO.load.volumes.empty() ? std::string() : mO.load.volumes.front();
        const auto j = nlohmann::json::parse(hello->payload.begin(), hello->payload.end(), nullptr, false);
        if (volume.empty() && j.is_object() && j.contains("volumes") && !j["volumes"].empty()) {
            volume = j["volumes"][0].value("id", "");
        }
        if (j.is_object() && j.contains("limits")) {
            mMaxMessageBytes = j["limits"].value("max_message_bytes", mMaxMessageBytes);
        }
        const nlohmann::json image = {{"width", mO.load.script.width}, {"height", mO.load.script.height}};
        return ws.sendText(nlohmann::json{
            {"type", "open"},
            {"volume", volume},
            {"view", {{"image", image}}},
            {"seq", 1}}.dump());
    }

    std::string view(uint32_t seq) {
        return nlohmann::json{
            {"type", "view"},
            {"seq", seq},
            {"view", {{"window", {{"level", -600 + static_cast<int>(seq % 50) * 20}, {"width", 1500}}}}}}
            .dump();
    }

    // A binary message must be a whole, decodable pair: anything else is a torn pair.
    void checkPair(const RawWebSocket::Message& m) {
        if (m.opcode != RawWebSocket::Binary) {
            return;
        }
        const bool ok = static_cast<bool>(proto::decodeFrame(m.payload));
        std::lock_guard lock(mTally.mutex);
        ++mTally.slowReaderPairs;
        if (!ok) {
            ++mTally.slowReaderTorn;
        }
    }

    void pause(int ms) const {
        for (int waited = 0; waited < ms && !mStop.load(); waited += 50) {
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
    }

    void slowReader() {
        RawWebSocket ws;
        if (!open(ws, 4096)) {
            return;
        }
        // Views at 20 a second, whole messages read at 3 a second: the server must coalesce for it.
        uint32_t seq = 2;
        for (int tick = 0; tick < 60 && !mStop.load(); ++tick) {
            if (!ws.sendText(view(seq++))) {
                return;
            }
            if (tick % 7 == 0) {
                auto m = ws.readMessage();
                if (!m) {
                    return;
                }
                checkPair(*m);
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        ws.close();
    }

    void neverReads() {
        RawWebSocket ws;
        if (!open(ws, 4096)) {
            return;
        }
        for (uint32_t seq = 2; seq < 42 && !mStop.load(); ++seq) {
            ws.sendText(view(seq));
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        ws.close();
    }

    void garbage() {
        std::uniform_int_distribution<int> byte(0, 255);
        auto noise = [&](std::size_t n) {
            std::string s(n, '\0');
            for (auto& c : s) {
                c = static_cast<char>(byte(mRng));
            }
            return s;
        };
        RawWebSocket ws;
        switch (mGarbage++ % 3) {
            case 0:  // noise instead of a handshake
                if (ws.connect(mO.load.host, mO.load.port, IO_TIMEOUT_MS)) {
                    ws.sendRaw(noise(4096));
                    ws.readSome(1);
                }
                break;
            case 1:  // noise as messages after a good handshake
                if (open(ws)) {
                    const char* texts[] = {"{",
                                           "[]",
                                           "{\"type\": 7}",
                                           "{\"type\": \"view\", \"view\": {\"window\": 3}}",
                                           "{\"type\": \"nope\"}",
                                           "{\"type\": \"open\", \"volume\": \"../../etc\"}"};
                    for (int n = 0; n < 24 && !mStop.load(); ++n) {
                        ws.sendText(n % 3 == 0 ? noise(200) : texts[n % std::size(texts)]);
                        ws.sendFrame(RawWebSocket::Binary, noise(100));
                    }
                    pause(200);
                }
                break;
            default:  // a reserved opcode: a protocol error the server must close on
                if (open(ws)) {
                    ws.sendFrame(3, noise(16));
                    ws.readMessage();
                }
                break;
        }
        ws.close();
    }

    void oversized() {
        RawWebSocket ws;
        if (mOversized++ % 2 == 0) {
            // Declares a gigabyte, sends 256 KB of it, vanishes.
            if (open(ws)) {
                ws.sendFrame(RawWebSocket::Text, std::string(256 * 1024, 'x'), true, 1LL << 30);
            }
            ws.vanish();
            return;
        }
        // A whole message twice the server's limit.
        if (open(ws)) {
            ws.sendText("{\"type\": \"view\", \"pad\": \"" + std::string(2 * mMaxMessageBytes, 'y') + "\"}");
            ws.readMessage();
        }
        ws.close();
    }

    void fragmented() {
        RawWebSocket ws;
        if (!open(ws)) {
            return;
        }
        // A view in one-byte fragments: a valid message the server must answer with a pair.
        const std::string v = view(7);
        bool sent = true;
        for (std::size_t i = 0; i < v.size() && sent; ++i) {
            sent = ws.sendFrame(i == 0 ? RawWebSocket::Text : RawWebSocket::Continuation, v.substr(i, 1),
                                i + 1 == v.size());
        }
        for (int n = 0; n < 8 && sent && !mStop.load(); ++n) {
            auto m = ws.readMessage();
            if (!m) {
                break;
            }
            checkPair(*m);
            if (m->opcode == RawWebSocket::Binary) {
                break;
            }
        }
        // Then a message that is never finished.
        ws.sendFrame(RawWebSocket::Text, "{\"type\": \"vi", false);
        ws.sendFrame(RawWebSocket::Continuation, "ew\", ", false);
        ws.vanish();
    }

    void vanishes() {
        RawWebSocket ws;
        if (open(ws)) {
            ws.sendText(view(3));
            ws.readSome(1000);  // part of hello's successor, likely mid-pair
        }
        ws.vanish();
    }

    void halfOpen() {
        RawWebSocket ws;
        if (ws.connect(mO.load.host, mO.load.port, IO_TIMEOUT_MS)) {
            ws.close();
        }
        if (ws.connect(mO.load.host, mO.load.port, IO_TIMEOUT_MS)) {
            ws.sendRaw("GET /stream HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websock");
            pause(300);
            ws.vanish();
        }
    }

    const SoakOptions& mO;
    Tally& mTally;
    std::atomic<bool>& mStop;
    std::mt19937 mRng{20261215};
    int mGarbage = 0;
    int mOversized = 0;
    std::size_t mMaxMessageBytes = 65536;
};

}  // namespace

double fitSlope(const std::vector<RssSample>& samples, double fromS) {
    double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (const auto& s : samples) {
        if (s.tS < fromS) {
            continue;
        }
        n += 1;
        sx += s.tS;
        sy += s.rssMb;
        sxx += s.tS * s.tS;
        sxy += s.tS * s.rssMb;
    }
    const double d = n * sxx - sx * sx;
    return n < 2 || d <= 0 ? 0.0 : (n * sxy - sx * sy) / d;
}

proto::Result<SoakReport> runSoak(const SoakOptions& o) {
    SoakReport r;
    r.durationS = o.durationS;
    r.warmupS = o.warmupS >= 0 ? o.warmupS : std::max(10.0, o.durationS / 4);
    r.maxSlopeMbPerHour =
        o.maxSlopeMbPerHour > 0 ? o.maxSlopeMbPerHour : SoakReport::DEFAULT_MAX_SLOPE_MB_PER_HOUR;
    r.rssSource = o.serverPid > 0 ? "/proc/" + std::to_string(o.serverPid) + "/status VmRSS"
                                  : "/metrics process_resident_memory_bytes";
    bool ok = false;
    r.rssStartMb = residentMb(o, ok);
    if (!ok) {
        return proto::makeError(proto::ErrorCode::NotFound,
                                "cannot read the server's resident memory from " + r.rssSource);
    }
    const auto metricsBefore = scrapeMetrics(o.load.host, o.load.port);

    const auto start = Clock::now();
    std::atomic<bool> stop{false};
    Tally tally;
    std::mutex rssMutex;
    std::thread sampler([&] {
        while (!stop.load()) {
            bool alive = false;
            const double mb = residentMb(o, alive);
            if (alive) {
                std::lock_guard lock(rssMutex);
                r.rss.push_back({secondsSince(start), mb});
            }
            for (int n = 0; n < 10 && !stop.load(); ++n) {
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
            }
        }
    });
    Misbehavers misbehavers(o, tally, stop);
    std::thread abuse([&] { misbehavers.run(); });

    // Well-behaved rounds on this thread until the duration is spent.
    while (secondsSince(start) + 2 < o.durationS) {
        LoadOptions round = o.load;
        round.clients = 2;
        round.stagger = 0;  // both replay the same states: their pairs must be byte-identical
        round.durationS = std::min(o.roundS, o.durationS - secondsSince(start) - 1);
        round.drainS = 5;
        auto report = runLoad(round);
        ++r.rounds;
        if (!report) {
            ++r.failedConnections;
            tally.problem("round " + std::to_string(r.rounds) + ": " + report.error().message);
            continue;
        }
        for (const auto& c : report->clients) {
            r.commands += c.commandsSent;
            r.pairs += c.pairs;
            r.lost += c.unanswered;
            r.wrong += c.wrongPairs;
            r.errors += c.errors;
            if (!c.connected) {
                ++r.failedConnections;
            }
            if (!c.failure.empty()) {
                tally.problem("round " + std::to_string(r.rounds) + " client " + std::to_string(c.client) +
                              ": " + c.failure);
            }
            for (const auto& e : c.errorSamples) {
                tally.problem("round " + std::to_string(r.rounds) + ": " + e);
            }
        }
    }
    stop = true;
    abuse.join();
    sampler.join();

    bool alive = false;
    r.rssEndMb = residentMb(o, alive);
    const auto metricsAfter = scrapeMetrics(o.load.host, o.load.port);
    r.serverAliveAtEnd = alive && static_cast<bool>(metricsAfter);
    if (metricsBefore && metricsAfter) {
        r.serverPairsSent = metricDelta(*metricsBefore, *metricsAfter, proto::metric::PAIRS_SENT);
    }
    r.episodes = tally.episodes;
    r.slowReaderPairs = tally.slowReaderPairs;
    r.slowReaderTorn = tally.slowReaderTorn;
    r.problems = tally.problems;
    r.slopeMbPerHour = fitSlope(r.rss, r.warmupS) * 3600.0;
    for (const auto& s : r.rss) {
        r.rssMaxMb = std::max(r.rssMaxMb, s.rssMb);
        if (r.rssAfterWarmupMb == 0 && s.tS >= r.warmupS) {
            r.rssAfterWarmupMb = s.rssMb;
        }
    }
    return r;
}

bool SoakReport::clean() const {
    return serverAliveAtEnd && lost == 0 && wrong == 0 && errors == 0 && failedConnections == 0 &&
           slowReaderTorn == 0 && pairs > 0 && slopeOk();
}

std::string SoakReport::table() const {
    std::ostringstream out;
    char line[256];
    std::snprintf(line, sizeof line, "soak: %.0f s (%d well-behaved rounds of 2 clients), RSS from %s\n",
                  durationS, rounds, rssSource.c_str());
    out << line;
    std::snprintf(
        line, sizeof line,
        "well-behaved: %llu commands, %llu pairs; lost %llu, wrong (torn, mismatched, bad seq or size) %llu, "
        "errors %llu, failed connections %llu\n",
        static_cast<unsigned long long>(commands), static_cast<unsigned long long>(pairs),
        static_cast<unsigned long long>(lost), static_cast<unsigned long long>(wrong),
        static_cast<unsigned long long>(errors), static_cast<unsigned long long>(failedConnections));
    out << line;
    out << "misbehaving episodes:";
    for (const auto& [name, count] : episodes) {
        out << " " << name << " " << count << ";";
    }
    std::snprintf(line, sizeof line, " slow readers' and fragmented senders' pairs %llu, torn %llu\n",
                  static_cast<unsigned long long>(slowReaderPairs),
                  static_cast<unsigned long long>(slowReaderTorn));
    out << line;
    std::snprintf(line, sizeof line, "server: %.0f pairs sent in all; %s at the end\n", serverPairsSent,
                  serverAliveAtEnd ? "alive" : "NOT ANSWERING");
    out << line;
    std::snprintf(
        line, sizeof line,
        "RSS MB: start %.1f, after the %.0f s warm-up %.1f, end %.1f, max %.1f; slope after warm-up "
        "%+.2f MB/h (bound %.0f MB/h), rise after warm-up %+.1f MB (bound %.1f): %s\n",
        rssStartMb, warmupS, rssAfterWarmupMb, rssEndMb, rssMaxMb, slopeMbPerHour, maxSlopeMbPerHour,
        rssEndMb - rssAfterWarmupMb, riseBoundMb(), slopeOk() ? "ok" : "OVER");
    out << line;
    for (const auto& p : problems) {
        out << "  problem: " << p << "\n";
    }
    out << (clean() ? "soak clean\n" : "soak NOT CLEAN\n");
    return out.str();
}

std::string SoakReport::csv() const {
    std::ostringstream out;
    out << "t_s,rss_mb\n";
    char line[64];
    for (const auto& s : rss) {
        std::snprintf(line, sizeof line, "%.2f,%.2f\n", s.tS, s.rssMb);
        out << line;
    }
    return out.str();
}

bool SoakReport::write(const std::string& csvPath, const std::string& pngPath) const {
    std::ofstream(csvPath) << csv();
    if (!std::ifstream(csvPath)) {
        return false;
    }
    if (pngPath.empty()) {
        return true;
    }
    // The fitted line is drawn from the warm-up on, over the samples.
    double meanT = 0, meanY = 0, n = 0;
    for (const auto& s : rss) {
        if (s.tS >= warmupS) {
            meanT += s.tS;
            meanY += s.rssMb;
            n += 1;
        }
    }
    if (n > 0) {
        meanT /= n;
        meanY /= n;
    }
    const double perS = slopeMbPerHour / 3600.0;
    const std::string script = csvPath + ".gp";
    std::ofstream gp(script);
    gp << "set terminal pngcairo size 1000,500\nset output '" << pngPath << "'\nset datafile separator ','\n"
       << "set key top left\nset xlabel 'seconds'\nset ylabel 'server RSS (MB)'\nset grid\n"
       << "set title 'slabcast soak: RSS over " << static_cast<int>(durationS) << " s; slope after warm-up "
       << slopeMbPerHour << " MB/h'\n"
       << "set arrow from " << warmupS << ", graph 0 to " << warmupS << ", graph 1 nohead dt 2\n"
       << "fit_line(x) = x < " << warmupS << " ? 1/0 : " << meanY << " + " << perS << " * (x - " << meanT
       << ")\n"
       << "plot '" << csvPath
       << "' using 1:2 skip 1 with lines title 'RSS', fit_line(x) with lines lw 2 title 'fit'\n";
    gp.close();
    if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) {
        std::fprintf(stderr, "slabcast-load: gnuplot not found; no plot (the CSV is %s)\n", csvPath.c_str());
        return true;
    }
    const std::string command = "gnuplot '" + script + "'";
    return std::system(command.c_str()) == 0;
}

}  // namespace slabcast::load
