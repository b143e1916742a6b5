// Volume-affine routing through Debian's nginx with the shipped configuration (deploy/nginx/), in
// front of three real slabcast-servers on loopback that each hold the same three volumes (replicas).
// slabcast-load runs through nginx with two clients a volume, each naming its volume in the URL, both
// at the same states, final pairs only:
//   - every pair is right (slabcast-load's checks: decodable, in order, the right size, and the same
//     bytes for the same state for every client, from whichever server: a reopened session's first
//     pair is of a state the dead backend had sent);
//   - each volume's sessions are all on one backend (read from the backends' /metrics);
//   - one backend is killed (SIGKILL, no goodbye): its clients reconnect (slabcast-load --reconnect,
//     the native viewer's back-off) through nginx, which skips the dead server and sends each of
//     its volumes, all of that volume's sessions, to one other; every outage is under MAX_OUTAGE_MS.
// Plus: a volume no server holds gets the servers' 404 through nginx.

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <regex>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "MetricsScrape.hpp"
#include "NginxProcess.hpp"
#include "ServerProcess.hpp"

namespace slabcast::testing {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

// The stated bound: from the loss of a connection to the first pair of the reopened session. The
// back-off's first wait is 250 ms; the rest is nginx skipping the dead server, a handshake and a
// render of a small view, on a 2-core machine that also runs other tests.
constexpr double MAX_OUTAGE_MS = 5000;

const std::vector<std::string> VOLUMES = {"phantom-48x48x16", "phantom-64x64x16", "phantom-56x56x12"};
constexpr int CLIENTS_PER_VOLUME = 2;

// slabcast_volume_sessions{volume="..."} by volume, from one backend; empty when it does not answer.
std::map<std::string, int> volumeSessions(int port) {
    std::map<std::string, int> out;
    const HttpReply r = httpGet(port, "/metrics", 3s);
    if (r.status != 200) {
        return out;
    }
    static const std::regex line(R"re(^slabcast_volume_sessions\{volume="([^"]+)"\} (\d+)$)re");
    std::istringstream in(r.body);
    for (std::string l; std::getline(in, l);) {
        std::smatch m;
        if (std::regex_match(l, m, line)) {
            out[m[1]] = std::stoi(m[2]);
        }
    }
    return out;
}

// Backend index -> its sessions by volume, for the backends in `alive`.
using Placement = std::map<int, std::map<std::string, int>>;

Placement placement(const std::vector<std::unique_ptr<ServerProcess>>& servers, const std::set<int>& alive) {
    Placement p;
    for (int i : alive) {
        p[i] = volumeSessions(servers[static_cast<std::size_t>(i)]->port());
    }
    return p;
}

// The backends holding sessions of `volume`, and how many sessions in all.
std::pair<std::set<int>, int> where(const Placement& p, const std::string& volume) {
    std::set<int> backends;
    int sessions = 0;
    for (const auto& [i, byVolume] : p) {
        const auto it = byVolume.find(volume);
        if (it != byVolume.end() && it->second > 0) {
            backends.insert(i);
            sessions += it->second;
        }
    }
    return {backends, sessions};
}

std::string describe(const Placement& p) {
    std::string s;
    for (const auto& [i, byVolume] : p) {
        s += "backend " + std::to_string(i) + ":";
        for (const auto& [v, n] : byVolume) {
            s += " " + v + "=" + std::to_string(n);
        }
        s += "\n";
    }
    return s;
}

// Polls the backends' /metrics (bounded) until every volume's sessions are all there.
bool waitForAllSessions(const std::vector<std::unique_ptr<ServerProcess>>& servers,
                        const std::set<int>& alive, Placement& seen, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
        seen = placement(servers, alive);
        bool all = true;
        for (const auto& v : VOLUMES) {
            all = all && where(seen, v).second == CLIENTS_PER_VOLUME;
        }
        if (all) {
            return true;
        }
        std::this_thread::sleep_for(50ms);  // polling a state, bounded by the deadline
    }
    return false;
}

TEST(NginxRouting, EachVolumeOnOneBackendAndClientsSurviveABackendKill) {
    std::vector<std::unique_ptr<ServerProcess>> servers;
    for (int i = 0; i < 3; ++i) {
        servers.push_back(std::make_unique<ServerProcess>(
            std::vector<std::string>{"--backend", "cpu", "--volume", "phantom:48x48x16", "--volume",
                                     "phantom:64x64x16", "--volume", "phantom:56x56x12"}));
        ASSERT_GT(servers.back()->port(), 0);
    }
    NginxProcess nginx(SLABCAST_NGINX_PATH, SLABCAST_NGINX_CONFIG_DIR,
                       {servers[0]->port(), servers[1]->port(), servers[2]->port()});
    ASSERT_GT(nginx.port(), 0);
    EXPECT_EQ(httpGet(nginx.port(), "/readyz").status, 200) << nginx.logs();

    // A volume that no server holds: each answers 404 (not held here), nginx tries the others, and
    // the last 404 with its reason reaches the client.
    const HttpReply missing =
        httpRequest(nginx.port(), websocketUpgradeRequest("/stream?volume=no-such-volume"), 5s);
    EXPECT_EQ(missing.status, 404) << missing.body;
    EXPECT_NE(missing.body.find("volume no-such-volume is not held by this server"), std::string::npos)
        << missing.body;

    const std::string report =
        std::filesystem::temp_directory_path() / ("slabcast-routing-" + std::to_string(getpid()) + ".json");
    const std::string clients = std::to_string(CLIENTS_PER_VOLUME * static_cast<int>(VOLUMES.size()));
    // clang-format off
    std::vector<std::string> load = {SLABCAST_LOAD_PATH, "--port", std::to_string(nginx.port()),
        "--clients", clients, "--rate", "15", "--duration", "8", "--width", "96", "--height", "96",
        "--script", "reading-room", "--stagger", "0", "--no-interactive", "--reconnect", "8",
        "--drain", "5", "--json", report};
    // clang-format on
    for (const auto& v : VOLUMES) {
        load.insert(load.end(), {"--volume", v});
    }
    auto run = std::async(std::launch::async, [load] { return runProgram(load, 120s); });

    // Every session in, and each volume's on one backend.
    std::set<int> alive = {0, 1, 2};
    Placement before;
    ASSERT_TRUE(waitForAllSessions(servers, alive, before, 20s)) << describe(before) << nginx.logs();
    std::map<std::string, int> home;
    for (const auto& v : VOLUMES) {
        const auto [backends, sessions] = where(before, v);
        EXPECT_EQ(backends.size(), 1u) << v << " is on several backends:\n" << describe(before);
        EXPECT_EQ(sessions, CLIENTS_PER_VOLUME) << v;
        home[v] = *backends.begin();
    }
    std::cout << "placement through nginx before the kill:\n" << describe(before);

    // Some streaming first (a state, not a time: pairs sent by the backends), so that the pairs of the
    // reopened sessions are compared with pairs of the same states from the dead backend.
    const auto streamed = [&] {
        double pairs = 0;
        for (int i : alive) {
            const auto m = load::scrapeMetrics("127.0.0.1", servers[static_cast<std::size_t>(i)]->port());
            pairs += m && m->count("slabcast_pairs_sent_total") ? m->at("slabcast_pairs_sent_total") : 0;
        }
        return pairs;
    };
    // At most 3 s of it, though: the load runs 8 s from its start, and a kill after its clients
    // have finished finds no session to move. Under ASan on a loaded machine 150 pairs once took
    // longer than the whole run, and the test failed with every session gone, not moved.
    const auto streamDeadline = Clock::now() + 3s;
    while (streamed() < 150 && Clock::now() < streamDeadline) {
        std::this_thread::sleep_for(50ms);  // polling a state, bounded by the deadline
    }

    // Kill the backend with the most sessions, without warning.
    int victim = home[VOLUMES[0]];
    int most = -1;
    for (const auto& [i, byVolume] : before) {
        int n = 0;
        for (const auto& [v, count] : byVolume) {
            n += count;
        }
        if (n > most) {
            most = n;
            victim = i;
        }
    }
    ASSERT_EQ(kill(servers[static_cast<std::size_t>(victim)]->pid(), SIGKILL), 0);
    const auto killedAt = Clock::now();
    alive.erase(victim);

    Placement after;
    ASSERT_TRUE(waitForAllSessions(servers, alive, after, 20s)) << describe(after) << nginx.logs();
    const double movedMs = std::chrono::duration<double, std::milli>(Clock::now() - killedAt).count();
    std::cout << "placement after killing backend " << victim << " (every session back within " << movedMs
              << " ms, by the backends' /metrics):\n"
              << describe(after);
    for (const auto& v : VOLUMES) {
        const auto [backends, sessions] = where(after, v);
        EXPECT_EQ(backends.size(), 1u) << v << " is on several backends after the kill:\n" << describe(after);
        EXPECT_FALSE(backends.count(victim));
        if (home[v] != victim) {
            EXPECT_EQ(*backends.begin(), home[v]) << v << "'s sessions moved though its backend lives";
        }
    }

    const ProgramResult result = run.get();
    std::cout << result.out;
    EXPECT_EQ(result.status, 0) << "slabcast-load through nginx was not clean:\n"
                                << result.out << nginx.logs();
    std::ifstream in(report);
    ASSERT_TRUE(in) << "no report at " << report;
    const json r = json::parse(in);
    std::filesystem::remove(report);
    EXPECT_TRUE(r.at("clean").get<bool>());
    EXPECT_EQ(r.at("total").at("wrong_pairs"), 0);
    EXPECT_EQ(r.at("total").at("unanswered_commands"), 0);
    // Both clients of a volume replay the same states: their pairs are compared byte for byte.
    EXPECT_GT(r.at("total").at("pairs_compared").get<int>(), 0);
    int reconnected = 0;
    for (const auto& c : r.at("clients")) {
        const std::string v = c.at("volume");
        const bool victims = home[v] == victim;
        if (victims) {
            EXPECT_GE(c.at("reconnects").get<int>(), 1) << "client " << c.at("client") << " of " << v;
            ++reconnected;
        } else {
            EXPECT_EQ(c.at("reconnects").get<int>(), 0) << "client " << c.at("client") << " of " << v;
        }
        for (const double outage : c.at("outages_ms")) {
            EXPECT_LT(outage, MAX_OUTAGE_MS) << "client " << c.at("client") << " of " << v;
        }
        EXPECT_GT(c.at("pairs").get<int>(), 0);
    }
    EXPECT_EQ(reconnected, most);
    std::cout << "killed backend " << victim << " with " << most << " sessions: " << reconnected
              << " clients reconnected, longest outage " << r.at("total").at("outage_ms_max") << " ms (bound "
              << MAX_OUTAGE_MS << " ms), wrong pairs " << r.at("total").at("wrong_pairs") << " of "
              << r.at("total").at("pairs") << " (" << r.at("total").at("pairs_compared")
              << " compared with another client's pair of the same state)\n";
}

}  // namespace
}  // namespace slabcast::testing
