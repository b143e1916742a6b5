// A link you can test on (issue 24 part 4): slabcast-server in a network namespace of its own, the
// client in another, joined by a veth pair with addresses of the test's own (10.200.K.1/30 and .2)
// and a `tc tbf` rate on the server's side. A forwarding proxy in the client's namespace adds 20 ms
// each way (netem is not available), so the client sees 40 ms of round trip on top of the link; the
// server's TCP sees the bottleneck but not that delay (its peer is the proxy).
//
// A rotation drag at 30 commands/s (view slab 37.5 mm, N = 45 on the default phantom, 512 x 512 an
// eye, the server's defaults) runs at 2, 5 and 20 Mbit/s, and at 2 Mbit/s by a client that offers the
// h264 stream (it decodes every pair in order, and measures the last command's interactive pair
// against its final). Printed, never asserted: pairs/s,
// command-to-pair latency p50 and p99, the interactive pairs' bytes, error and JPEG quality, when
// the last command's final pair arrived, and the server's link estimate. Asserted: that final pair
// arrives, seqs never go backwards, and the server's queue stays bounded (stats link
// max_queued_bytes at most two pairs and the slack).
//
// SLABCAST_LINK_VOLUME and SLABCAST_LINK_VIEW run the drags on another volume and view (the
// issue's bars are for a real CT: e.g. the ch2 brain MRI, tests/integration/README or EncodeBench.md).
// SLABCAST_LINK_TRACE=1 prints each drag's tail and the qdisc's and sockets' counters, =2 every pair
// with its command's age; SLABCAST_LINK_NO_JPEG_LS=1 makes the client offer no jpeg_ls finals.
//
// Traffic goes only to loopback or to the addresses inside the two namespaces this test makes; it
// deletes them at the end, also on failure. Skipped (77) where a namespace cannot be made (not
// root, no ip or tc, no tbf).

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "ServerProcess.hpp"
#include "TestClient.hpp"
#include "render/ImageError.hpp"
#include "slabcast/connection/StreamDecoder.hpp"
#include "slabcast/proto/FrameHeader.hpp"

namespace slabcast::testing {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

std::string findTool(const char* name) {
    for (const char* dir : {"/usr/sbin/", "/sbin/", "/usr/bin/", "/bin/"}) {
        const std::string path = std::string(dir) + name;
        if (access(path.c_str(), X_OK) == 0) {
            return path;
        }
    }
    return {};
}

// The two namespaces and the veth pair between them; deleted on destruction.
class LinkNamespaces {
  public:
    LinkNamespaces() {
        const int k = static_cast<int>(getpid() % 250) + 1;
        const std::string id = std::to_string(getpid());
        server = "slabcast-link-s-" + id;
        client = "slabcast-link-c-" + id;
        serverIf = "slcs" + std::to_string(getpid() % 100000);
        clientIf = "slcc" + std::to_string(getpid() % 100000);
        serverIp = "10.200." + std::to_string(k) + ".1";
        clientIp = "10.200." + std::to_string(k) + ".2";
        mIp = findTool("ip");
        mTc = findTool("tc");
        if (geteuid() != 0) {
            why = "not root: a network namespace cannot be made";
            return;
        }
        if (mIp.empty() || mTc.empty()) {
            why = "ip or tc is not installed";
            return;
        }
        removeStale();
        mMade = ip({"netns", "add", server});
        ok = mMade && ip({"netns", "add", client}) &&
             ip({"link", "add", serverIf, "type", "veth", "peer", "name", clientIf}) &&
             ip({"link", "set", serverIf, "netns", server}) &&
             ip({"link", "set", clientIf, "netns", client}) &&
             in(server, {mIp, "addr", "add", serverIp + "/30", "dev", serverIf}) &&
             in(client, {mIp, "addr", "add", clientIp + "/30", "dev", clientIf}) &&
             in(server, {mIp, "link", "set", serverIf, "up"}) &&
             in(client, {mIp, "link", "set", clientIf, "up"}) &&
             in(server, {mIp, "link", "set", "lo", "up"}) && in(client, {mIp, "link", "set", "lo", "up"}) &&
             setRate(20);
        if (!ok) {
            why = "cannot make the namespaces, the veth pair or a tbf qdisc";
        }
    }
    ~LinkNamespaces() {
        if (mMade) {
            ip({"netns", "del", client});
            ip({"netns", "del", server});  // takes the veth pair with it
        }
    }
    LinkNamespaces(const LinkNamespaces&) = delete;
    LinkNamespaces& operator=(const LinkNamespaces&) = delete;

    // The server's side of the link sends at most this rate.
    bool setRate(int mbit) {
        return in(server, {mTc, "qdisc", "replace", "dev", serverIf, "root", "tbf", "rate",
                           std::to_string(mbit) + "mbit", "burst", "16kb", "latency", "200ms"});
    }
    // The calling thread (and the threads and processes it starts from now on) enters `name`.
    static bool enter(const std::string& name) {
        const int fd = open(("/var/run/netns/" + name).c_str(), O_RDONLY | O_CLOEXEC);
        const bool entered = fd >= 0 && setns(fd, CLONE_NEWNET) == 0;
        if (fd >= 0) {
            close(fd);
        }
        return entered;
    }

    bool ok = false;
    std::string why;
    std::string server, client, serverIf, clientIf, serverIp, clientIp;

  private:
    // The namespaces of an earlier run that was killed before it could delete them (its pid gone).
    void removeStale() {
        std::error_code ec;
        for (const auto& entry : std::filesystem::directory_iterator("/var/run/netns", ec)) {
            const std::string name = entry.path().filename().string();
            for (const char* prefix : {"slabcast-link-s-", "slabcast-link-c-"}) {
                if (name.rfind(prefix, 0) != 0) {
                    continue;
                }
                const std::string pid = name.substr(std::strlen(prefix));
                if (!std::filesystem::exists("/proc/" + pid, ec)) {
                    ip({"netns", "del", name});
                }
            }
        }
    }
    bool ip(std::vector<std::string> args) {
        args.insert(args.begin(), mIp);
        return runProgram(args, 10s).status == 0;
    }
    bool in(const std::string& ns, std::vector<std::string> args) {
        args.insert(args.begin(), {mIp, "netns", "exec", ns});
        return runProgram(args, 10s).status == 0;
    }
    std::string mIp, mTc;
    bool mMade = false;
};

// Forwards one TCP connection at a time from 127.0.0.1:port() to target, each byte delayed by
// oneWay in each direction. Its thread lives in the namespace of the thread that made it.
class DelayProxy {
  public:
    DelayProxy(const std::string& targetIp, int targetPort, std::chrono::milliseconds oneWay)
        : mDelay(oneWay) {
        mTarget.sin_family = AF_INET;
        mTarget.sin_port = htons(static_cast<uint16_t>(targetPort));
        inet_pton(AF_INET, targetIp.c_str(), &mTarget.sin_addr);
        mListen = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_in local{};
        local.sin_family = AF_INET;
        local.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        socklen_t n = sizeof local;
        if (bind(mListen, reinterpret_cast<sockaddr*>(&local), sizeof local) == 0 &&
            ::listen(mListen, 4) == 0 && getsockname(mListen, reinterpret_cast<sockaddr*>(&local), &n) == 0) {
            mPort = ntohs(local.sin_port);
        }
        mThread = std::thread([this] { run(); });
    }
    ~DelayProxy() {
        mStop = true;
        mThread.join();
        close(mListen);
    }
    DelayProxy(const DelayProxy&) = delete;
    DelayProxy& operator=(const DelayProxy&) = delete;
    int port() const { return mPort; }

  private:
    struct Direction {
        int from = -1;
        int to = -1;
        std::deque<std::pair<Clock::time_point, std::string>> queue;
    };

    void run() {
        while (!mStop) {
            pollfd p{mListen, POLLIN, 0};
            if (poll(&p, 1, 10) <= 0) {
                continue;
            }
            const int a = accept4(mListen, nullptr, nullptr, SOCK_CLOEXEC);
            const int b = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
            if (a >= 0 && b >= 0 &&
                connect(b, reinterpret_cast<const sockaddr*>(&mTarget), sizeof mTarget) == 0) {
                forward(a, b);
            }
            close(a);
            close(b);
        }
    }

    // Until either side closes or the proxy stops.
    void forward(int a, int b) {
        fcntl(a, F_SETFL, O_NONBLOCK);
        fcntl(b, F_SETFL, O_NONBLOCK);
        // Each message goes on when read, as the clients' and the server's own sockets send it (lws
        // sets TCP_NODELAY): with Nagle's algorithm, a command behind an ack waited for the server's
        // TCP acknowledgement, which queues behind the pairs in the bottleneck: 30 to 40 ms every few
        // commands, and the server took two commands at once (a 2 Mbit/s video drag lost one pair in 6).
        const int one = 1;
        setsockopt(a, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        setsockopt(b, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        Direction dirs[2] = {{a, b, {}}, {b, a, {}}};
        while (!mStop) {
            pollfd fds[2] = {{a, POLLIN, 0}, {b, POLLIN, 0}};
            if (poll(fds, 2, 2) < 0) {
                return;
            }
            const auto now = Clock::now();
            for (Direction& d : dirs) {
                char buffer[65536];
                const ssize_t n = read(d.from, buffer, sizeof buffer);
                if (n == 0) {
                    return;
                }
                if (n > 0) {
                    d.queue.emplace_back(now + mDelay, std::string(buffer, static_cast<std::size_t>(n)));
                }
                while (!d.queue.empty() && d.queue.front().first <= now) {
                    std::string& data = d.queue.front().second;
                    const ssize_t w = write(d.to, data.data(), data.size());
                    if (w < 0) {
                        break;  // full (EAGAIN): later; a closed peer ends the read side
                    }
                    data.erase(0, static_cast<std::size_t>(w));
                    if (!data.empty()) {
                        break;
                    }
                    d.queue.pop_front();
                }
            }
        }
    }

    std::chrono::milliseconds mDelay;
    sockaddr_in mTarget{};
    int mListen = -1;
    int mPort = 0;
    std::atomic<bool> mStop{false};
    std::thread mThread;
};

struct DragResult {
    double pairsPerS = 0;
    double p50Ms = 0;
    double p99Ms = 0;
    std::size_t interactivePairs = 0;
    double interactiveBytesMean = 0;
    double interactiveErrorMean = 0;
    std::map<int, int> jpegQualities;  // interactive pairs by JPEG quality
    std::map<int, int> settings;       // interactive pairs by quality ladder step
    double interactivePerS = 0;        // interactive pairs a second while they came
    double renderMsSum = 0, encodeMsSum = 0;
    std::size_t maxPairBytes = 0;
    double finalAfterMs = -1;  // the last command's final pair, after that command
    std::size_t finalBytes = 0;
    proto::Encoding finalEncoding = proto::Encoding::Raw;
    bool seqsInOrder = true;
    nlohmann::json stats;
    // A video drag (the client offers h264): every pair decoded in order by the client library.
    std::size_t fullSizePairs = 0;        // interactive pairs of 512 x 512 an eye
    std::size_t undecoded = 0;            // pairs that did not decode
    std::size_t keyframes = 0;            // h264 IDRs
    double lastInteractiveError = -1;     // the last command's interactive pair against its final, counts
    double lastInteractiveReported = -1;  // and what its header reported
    int lateCommands = 0;                 // commands sent 5 ms or more after they were due
    double maxLateMs = 0;
};

double percentile(std::vector<double> v, double p) {
    if (v.empty()) {
        return 0;
    }
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

constexpr int COMMANDS = 90;  // 3 s at 30 a second
constexpr auto COMMAND_INTERVAL = std::chrono::microseconds(1000000 / 30);

// As a client shows it: upscaled bilinearly to the final's size (quality::compareToReference).
double meanAbs(const payload::GreyImage& shown, const payload::GreyImage& accurate) {
    const auto e = quality::compareToReference(shown, accurate, false, 1);
    return e ? e->meanAbsCounts : -1;
}

// A video client decodes every pair (the h264 stream in order); the others only the last command's
// interactive pair and its final, to measure the one against the other.
void decodePair(DragResult& r, connection::StreamDecoder& decoder, const std::vector<uint8_t>& message,
                const proto::FrameHeader& h, std::optional<payload::StereoPair>& lastInteractive) {
    r.keyframes += (h.flags & proto::FRAME_KEYFRAME) != 0;
    auto pair = decoder.decode(message);
    if (!pair) {
        r.undecoded++;
        ADD_FAILURE() << "seq " << h.seq << ": " << pair.error().message;
        return;
    }
    if (!h.isFinal() && h.seq == COMMANDS) {
        lastInteractive = std::move(pair->images);
    } else if (h.isFinal() && h.seq == COMMANDS && lastInteractive) {
        r.lastInteractiveError = (meanAbs(lastInteractive->left, pair->images.left) +
                                  meanAbs(lastInteractive->right, pair->images.right)) /
                                 2;
    }
}

DragResult drag(TestClient& client, bool video) {
    DragResult r;
    auto hello = client.nextJson();
    EXPECT_TRUE(hello && hello->value("type", "") == "hello");
    connection::StreamDecoder decoder;
    std::optional<payload::StereoPair> lastInteractive;
    // Like slabcast-view, the client decodes jpeg_ls finals for slow links (SLABCAST_LINK_NO_JPEG_LS:
    // it does not, for an A/B).
    nlohmann::json settings = {{"type", "settings"}};
    if (!std::getenv("SLABCAST_LINK_NO_JPEG_LS")) {
        settings["slow_link_encoding"] = "jpeg_ls";
    }
    if (video) {
        settings["interactive_encoding"] = "h264";
    }
    client.sendJson(settings);
    nlohmann::json view = {{"image", {{"width", 512}, {"height", 512}}}, {"slab", {{"thickness_mm", 37.5}}}};
    view.merge_patch(
        nlohmann::json::parse(std::getenv("SLABCAST_LINK_VIEW") ? std::getenv("SLABCAST_LINK_VIEW") : "{}"));
    const std::string volume = hello ? hello->at("volumes").at(0).value("id", "phantom") : "phantom";
    client.sendJson({{"type", "open"}, {"volume", volume}, {"view", view}});
    std::vector<Clock::time_point> sent(COMMANDS + 1);
    std::vector<double> latencies;
    int answered = 0;  // commands 1..answered have their latency
    uint32_t lastSeq = 0;
    double bytesSum = 0;
    double errorSum = 0;
    // The drag starts once the open's final pair is in (at 2 Mbit/s it takes about a second): the
    // latencies are the drag's, not the open's.
    for (const auto openBy = Clock::now() + 20s; Clock::now() < openBy;) {
        auto m = client.next(1s);
        auto frame =
            m && m->binary ? proto::decodeFrame(m->data) : proto::Result<proto::DecodedFrame>(proto::Error{});
        if (frame) {
            client.sendJson({{"type", "ack"}, {"seq", frame->header.seq}});
            if (video) {
                decodePair(r, decoder, m->data, frame->header, lastInteractive);
            }
            break;
        }
    }
    const auto start = Clock::now();
    const auto deadline = start + COMMAND_INTERVAL * COMMANDS + 20s;
    Clock::time_point firstPair{};
    Clock::time_point lastPair{};
    Clock::time_point firstInteractive{};
    Clock::time_point lastInteractiveAt{};
    std::size_t pairs = 0;
    int next = 1;
    while (Clock::now() < deadline && r.finalAfterMs < 0) {
        const auto due = start + COMMAND_INTERVAL * (next - 1);
        if (next <= COMMANDS && Clock::now() >= due) {
            client.sendJson(
                {{"type", "view"}, {"seq", next}, {"view", {{"rotation", {{"y_deg", 2.0 * next}}}}}});
            sent[static_cast<std::size_t>(next)] = Clock::now();
            const double late =
                std::chrono::duration<double, std::milli>(sent[static_cast<std::size_t>(next)] - due).count();
            r.lateCommands += late >= 5;
            r.maxLateMs = std::max(r.maxLateMs, late);
            ++next;
            continue;
        }
        const auto wait = next <= COMMANDS ? std::max(due - Clock::now(), Clock::duration(1ms)) : 200ms;
        auto m = client.next(std::chrono::duration_cast<std::chrono::milliseconds>(wait) + 1ms);
        if (m && !m->binary) {
            const auto reply = nlohmann::json::parse(m->text, nullptr, false);
            EXPECT_FALSE(reply.is_object() && reply.value("type", "") == "error")
                << m->text;  // an ack refused
        }
        if (!m || !m->binary) {
            continue;
        }
        const auto now = Clock::now();
        auto frame = proto::decodeFrame(m->data);
        EXPECT_TRUE(frame.hasValue());
        if (!frame) {
            continue;
        }
        const proto::FrameHeader& h = frame->header;
        r.seqsInOrder = r.seqsInOrder && h.seq >= lastSeq;
        lastSeq = h.seq;
        r.maxPairBytes = std::max(r.maxPairBytes, m->data.size());
        client.sendJson({{"type", "ack"}, {"seq", h.seq}});
        if (video || h.seq == COMMANDS) {
            decodePair(r, decoder, m->data, h, lastInteractive);
        }
        // SLABCAST_LINK_TRACE=1: the drag's tail; =2: every pair, with its command's age.
        if (const char* trace = std::getenv("SLABCAST_LINK_TRACE");
            trace && (next > COMMANDS || h.isFinal() || std::string(trace) == "2")) {
            const auto ms = [](Clock::duration d) {
                return std::chrono::duration<double, std::milli>(d).count();
            };
            std::printf(
                "  trace +%.0f ms seq %u (%.0f ms after its command) final %d bytes %zu render %.1f "
                "encode %.1f step %u q %u\n",
                ms(now - sent[COMMANDS]), h.seq,
                h.seq ? ms(now - sent[std::min<std::size_t>(h.seq, COMMANDS)]) : 0.0, h.isFinal() ? 1 : 0,
                m->data.size(), h.renderUs / 1000.0, h.encodeUs / 1000.0, unsigned{h.setting},
                unsigned{h.quality});
        }
        if (h.seq == 0) {
            continue;  // the open's pair
        }
        firstPair = pairs++ == 0 ? now : firstPair;
        lastPair = now;
        while (answered < static_cast<int>(h.seq) && answered + 1 < next) {
            ++answered;
            latencies.push_back(
                std::chrono::duration<double, std::milli>(now - sent[static_cast<std::size_t>(answered)])
                    .count());
        }
        if (!h.isFinal()) {
            firstInteractive = r.interactivePairs == 0 ? now : firstInteractive;
            lastInteractiveAt = now;
            r.renderMsSum += h.renderUs / 1000.0;
            r.encodeMsSum += h.encodeUs / 1000.0;
            r.settings[h.setting]++;
            r.interactivePairs++;
            r.fullSizePairs += h.width == 512 && h.height == 512;
            bytesSum += static_cast<double>(m->data.size());
            errorSum += h.errorCentiCounts == proto::FRAME_ERROR_UNMEASURED ? 0 : h.errorCentiCounts / 100.0;
            r.jpegQualities[h.quality]++;
            if (h.seq == COMMANDS) {
                r.lastInteractiveReported =
                    h.errorCentiCounts == proto::FRAME_ERROR_UNMEASURED ? -1 : h.errorCentiCounts / 100.0;
            }
        } else if (h.seq == COMMANDS) {
            r.finalBytes = m->data.size();
            r.finalEncoding = h.encoding;
            r.finalAfterMs = std::chrono::duration<double, std::milli>(now - sent[COMMANDS]).count();
        }
    }
    const double seconds = std::chrono::duration<double>(lastPair - firstPair).count();
    r.pairsPerS = seconds > 0 ? static_cast<double>(pairs - 1) / seconds : 0;
    const double dragSeconds = std::chrono::duration<double>(lastInteractiveAt - firstInteractive).count();
    r.interactivePerS = dragSeconds > 0 ? static_cast<double>(r.interactivePairs - 1) / dragSeconds : 0;
    r.p50Ms = percentile(latencies, 0.50);
    r.p99Ms = percentile(latencies, 0.99);
    if (r.interactivePairs) {
        r.interactiveBytesMean = bytesSum / static_cast<double>(r.interactivePairs);
        r.interactiveErrorMean = errorSum / static_cast<double>(r.interactivePairs);
    }
    client.sendJson({{"type", "stats"}});
    for (int i = 0; i < 10 && r.stats.is_null(); ++i) {
        auto reply = client.nextJson(10s);
        if (reply && reply->value("type", "") == "stats") {
            r.stats = *reply;
        }
        EXPECT_FALSE(reply && reply->value("type", "") == "error") << reply->dump();
    }
    return r;
}

void report(int mbit, const DragResult& r, bool video) {
    const nlohmann::json link = r.stats.value("link", nlohmann::json::object());
    std::string qualities;
    for (const auto& [q, n] : r.jpegQualities) {
        qualities += " q" + std::to_string(q) + ":" + std::to_string(n);
    }
    std::printf(
        "link %2d Mbit/s: %.1f pairs/s, latency p50 %.0f ms p99 %.0f ms, %zu interactive pairs of %.0f bytes "
        "mean, error %.2f counts,%s; last command's final pair after %.0f ms; server's link estimate %.2f "
        "Mbit/s, rtt %.1f ms, max queued %llu bytes, pairs held %llu, last ack after %.0f ms\n",
        mbit, r.pairsPerS, r.p50Ms, r.p99Ms, r.interactivePairs, r.interactiveBytesMean,
        r.interactiveErrorMean, qualities.c_str(), r.finalAfterMs,
        link.value("rate_bytes_per_s", 0.0) * 8 / 1e6, link.value("rtt_ms", 0.0),
        static_cast<unsigned long long>(link.value("max_queued_bytes", 0ULL)),
        static_cast<unsigned long long>(link.value("pairs_held", 0ULL)),
        link.contains("ack_delay_ms") && link["ack_delay_ms"].is_number() ? link["ack_delay_ms"].get<double>()
                                                                          : -1.0);
    std::string steps;
    for (const auto& [step, n] : r.settings) {
        steps += " s" + std::to_string(step) + ":" + std::to_string(n);
    }
    const double n = std::max<double>(1, static_cast<double>(r.interactivePairs));
    std::printf(
        "  interactive: %.1f pairs/s while they came, render %.1f ms and encode %.1f ms mean, steps%s; "
        "%d commands sent 5 ms late or more (at most %.0f ms)\n",
        r.interactivePerS, r.renderMsSum / n, r.encodeMsSum / n, steps.c_str(), r.lateCommands, r.maxLateMs);
    if (video) {
        std::printf("  video: %zu keyframes, %zu did not decode\n", r.keyframes, r.undecoded);
    }
    std::printf(
        "  %zu of %zu interactive pairs full size; the last command's interactive pair, as shown, %.2f "
        "counts from its final (measured here; its header reported %.2f); that final %zu bytes of %s "
        "(stats link.final_encoding %s)\n",
        r.fullSizePairs, r.interactivePairs, r.lastInteractiveError, r.lastInteractiveReported, r.finalBytes,
        std::string(proto::encodingName(r.finalEncoding)).c_str(),
        link.contains("final_encoding") ? link["final_encoding"].dump().c_str() : "absent");
    std::fflush(stdout);
}

TEST(LinkTest, DragsAt2And5And20MbitWithoutAGrowingQueue) {
    LinkNamespaces net;
    if (!net.ok) {
        GTEST_SKIP() << net.why;
    }
    // The server starts in its namespace (a child inherits the thread's), listening on its
    // addresses only (0.0.0.0 there is its loopback and its end of the veth pair).
    ASSERT_TRUE(LinkNamespaces::enter(net.server));
    ServerProcess::Options options;
    options.bindAddress = "0.0.0.0";
    options.timeout = 120s;
    // SLABCAST_LINK_VOLUME (a volume source) replaces the phantom, SLABCAST_LINK_VIEW (a partial view)
    // is applied to the drag's: e.g. /tmp/ch2.nii.gz and {"window": {"level": 100, "width": 200}}.
    std::vector<std::string> args{"--backend", "cpu", "--allow-no-token"};
    if (const char* volume = std::getenv("SLABCAST_LINK_VOLUME")) {
        args.insert(args.end(), {"--volume", volume});
    }
    ServerProcess server(args, options);
    ASSERT_GT(server.port(), 0);
    // The rest of the test (its proxy and its clients) runs in the client's namespace.
    ASSERT_TRUE(LinkNamespaces::enter(net.client));
    DelayProxy proxy(net.serverIp, server.port(), 20ms);
    ASSERT_GT(proxy.port(), 0);
    // The three rates with the server's defaults, then 2 Mbit/s by a client that offers h264.
    for (const auto& [mbit, video] : {std::pair{2, false}, {5, false}, {20, false}, {2, true}}) {
        ASSERT_TRUE(net.setRate(mbit));
        auto client = TestClient::connect(proxy.port());
        ASSERT_TRUE(client);
        const DragResult r = drag(*client, video);
        report(mbit, r, video);
        if (std::getenv("SLABCAST_LINK_TRACE")) {
            std::system(("ip netns exec " + net.server + " tc -s qdisc show dev " + net.serverIf).c_str());
            std::system(("ip netns exec " + net.server + " ss -ti").c_str());
        }
        EXPECT_EQ(r.undecoded, 0u);
        EXPECT_GE(r.finalAfterMs, 0) << "the last command's final pair did not arrive at " << mbit
                                     << " Mbit/s";
        EXPECT_TRUE(r.seqsInOrder);
        // No growing queue: at most the pair being sent, one behind it and the pipe's slack.
        EXPECT_TRUE(r.stats.contains("link"));
        if (r.stats.contains("link")) {
            EXPECT_LE(r.stats["link"].value("max_queued_bytes", 0ULL), 2 * r.maxPairBytes + 65536)
                << "at " << mbit << " Mbit/s";
        }
    }
}

}  // namespace
}  // namespace slabcast::testing
