// slabcast-load against a real server: a short bounded run must be clean (no lost, wrong or
// unanswered pairs, no errors) and report what it measured, bytes a pair and the link's share used
// among it; a --video run (the h264 stream) is clean too.

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ServerProcess.hpp"

namespace slabcast::testing {
namespace {

using namespace std::chrono_literals;

// slabcast-load against the server on `port`: `options` (words split at spaces), then --stagger 0,
// --json `json` and `more`.
ProgramResult runLoad(int port, const std::string& options, const std::filesystem::path& json,
                      const std::vector<std::string>& more = {}) {
    std::vector<std::string> argv = {SLABCAST_LOAD_PATH, "--port", std::to_string(port)};
    std::istringstream words(options);
    for (std::string w; words >> w;) {
        argv.push_back(w);
    }
    argv.insert(argv.end(), {"--stagger", "0", "--json", json.string()});
    argv.insert(argv.end(), more.begin(), more.end());
    return runProgram(argv, 90s);
}

// slabcast-load's --json report (null when the file is missing or not JSON).
nlohmann::json readReport(const std::filesystem::path& json) {
    std::ifstream in(json);
    return nlohmann::json::parse(in, nullptr, false);
}

TEST(LoadTool, BoundedRunIsCleanAndReported) {
    ServerProcess server({"--volume", "phantom:64x64x16", "--backend", "reference"});
    ASSERT_GT(server.port(), 0);
    const auto dir = std::filesystem::temp_directory_path();
    const auto json = dir / ("slabcast-load-" + std::to_string(getpid()) + ".json");
    const auto csv = dir / ("slabcast-load-" + std::to_string(getpid()) + ".csv");
    const auto run =
        runLoad(server.port(), "--clients 3 --rate 40 --duration 1.5 --count 50 --width 32 --height 32", json,
                {"--csv", csv.string()});
    EXPECT_EQ(run.status, 0) << run.out;
    const auto report = readReport(json);
    ASSERT_TRUE(report.is_object()) << run.out;
    const auto& total = report.at("total");
    EXPECT_TRUE(report.at("clean").get<bool>());
    EXPECT_EQ(report.at("clients").size(), 3u);
    EXPECT_GT(total.at("commands").get<int>(), 10);
    EXPECT_GT(total.at("pairs").get<int>(), 3);
    EXPECT_GT(total.at("pairs_final").get<int>(), 0);
    EXPECT_EQ(total.at("wrong_pairs"), 0);
    EXPECT_EQ(total.at("errors"), 0);
    EXPECT_GT(total.at("latency_ms").at("samples").get<int>(), 0);
    EXPECT_GE(total.at("latency_ms").at("p99").get<double>(), total.at("latency_ms").at("p50").get<double>());
    // Bytes a pair, final and interactive apart: means that add back up to the bytes received.
    const double pairs = total.at("pairs").get<double>();
    EXPECT_NEAR(total.at("bytes_per_pair").get<double>() * pairs, total.at("bytes").get<double>(), 1.0);
    EXPECT_NEAR(total.at("bytes_per_final_pair").get<double>() * total.at("pairs_final").get<double>() +
                    total.at("bytes_per_interactive_pair").get<double>() *
                        total.at("pairs_interactive").get<double>(),
                total.at("bytes").get<double>(), 1.0);
    // A header and two 32x32 8-bit eyes, zstd_delta: more than the header, less than the raw eyes' room.
    EXPECT_GT(total.at("bytes_per_final_pair").get<double>(), 48.0);
    EXPECT_LT(total.at("bytes_per_final_pair").get<double>(), 2.0 * 32 * 32 + 1024);
    // The link: every session's stats reply carried the server's estimate. On loopback a link that
    // drains each pair at once is usually not measured (share null); where it is, the share is a
    // positive fraction of the estimate.
    const auto& link = total.at("link");
    EXPECT_EQ(link.at("sessions_reported").get<int>(), 3) << link.dump();
    const int measured = link.at("sessions_measured").get<int>();
    EXPECT_GE(measured, 0);
    EXPECT_LE(measured, 3);
    if (measured == 0) {
        EXPECT_TRUE(link.at("share_used").is_null()) << link.dump();
    } else {
        EXPECT_GT(link.at("rate_bytes_per_s").get<double>(), 0) << link.dump();
        EXPECT_GT(link.at("share_used").get<double>(), 0) << link.dump();
        EXPECT_TRUE(std::isfinite(link.at("share_used").get<double>())) << link.dump();
    }
    for (const auto& client : report.at("clients")) {
        EXPECT_TRUE(client.at("link").contains("share_used")) << client.dump();
        EXPECT_GT(client.at("bytes_per_pair").get<double>(), 0) << client.dump();
    }
    EXPECT_NE(run.out.find("KB/pair"), std::string::npos) << run.out;
    EXPECT_NE(run.out.find("bytes a pair"), std::string::npos) << run.out;
    // What the run cost, from the server's /metrics: every pair the clients got was sent by it (and
    // no other client used this server), and it spent CPU on them.
    const auto& resources = report.at("resources");
    ASSERT_TRUE(resources.contains("server")) << resources.dump();
    const auto& srv = resources.at("server");
    EXPECT_EQ(srv.at("pairs_sent").get<double>(), total.at("pairs").get<double>());
    EXPECT_GT(srv.at("renders").get<double>(), 0);
    EXPECT_GT(srv.at("cpu_s").get<double>(), 0);
    EXPECT_GT(srv.at("cpu_ms_per_pair").get<double>(), 0);
    EXPECT_GT(resources.at("load_cpu_s").get<double>(), 0);
    EXPECT_NE(run.out.find("CPU ms a pair"), std::string::npos) << run.out;
    std::ifstream csvIn(csv);
    std::string header;
    std::getline(csvIn, header);
    EXPECT_EQ(header.rfind("client,commands,pairs", 0), 0u);
    EXPECT_NE(header.find(",bytes_per_pair,bytes_per_final_pair,bytes_per_interactive_pair,"),
              std::string::npos)
        << header;
    EXPECT_NE(header.find(",link_share_used"), std::string::npos) << header;
    std::filesystem::remove(json);
    std::filesystem::remove(csv);
}

// --video: each client decodes its session's h264 stream (a frame that does not decode would be a
// wrong pair), and the finals of the same state are still compared across clients.
TEST(LoadTool, AVideoRunIsClean) {
    ServerProcess server({"--volume", "phantom:64x64x16", "--backend", "cpu"});
    ASSERT_GT(server.port(), 0);
    const auto json = std::filesystem::temp_directory_path() /
                      ("slabcast-load-video-" + std::to_string(getpid()) + ".json");
    const auto run = runLoad(
        server.port(),
        "--clients 2 --rate 30 --duration 1.5 --script rotate --width 128 --height 128 --video", json);
    EXPECT_EQ(run.status, 0) << run.out;
    const auto report = readReport(json);
    ASSERT_TRUE(report.is_object()) << run.out;
    EXPECT_TRUE(report.at("clean").get<bool>()) << run.out;
    EXPECT_GT(report.at("total").at("pairs_interactive").get<int>(), 3) << run.out;
    std::filesystem::remove(json);
}

TEST(LoadTool, PrintViewsListsWhatARunSendsInterleavedByCommand) {
    const auto run = runProgram({SLABCAST_LOAD_PATH, "--print-views", "--clients", "3", "--rate", "10",
                                 "--duration", "1", "--script", "rotate", "--stagger", "97"},
                                30s);
    ASSERT_EQ(run.status, 0) << run.out;
    std::istringstream lines(run.out);
    std::vector<nlohmann::json> views;
    for (std::string line; std::getline(lines, line);) {
        if (!line.empty() && line[0] == '{') {
            views.push_back(nlohmann::json::parse(line));
        }
    }
    ASSERT_EQ(views.size(), 33u);  // 11 commands (at 0, 0.1, ... 1 s) for each of 3 clients
    // Command 1 of client 0, then of client 1 (script index 97 + 1), then client 2 (2 * 97 + 1).
    EXPECT_NEAR(views[0].at("rotation").at("y_deg").get<double>(), -180 + 1 * 0.37, 1e-9);
    EXPECT_NEAR(views[1].at("rotation").at("y_deg").get<double>(), -180 + 98 * 0.37, 1e-9);
    EXPECT_NEAR(views[2].at("rotation").at("y_deg").get<double>(), -180 + 195 * 0.37, 1e-9);
    EXPECT_NEAR(views[3].at("rotation").at("y_deg").get<double>(), -180 + 2 * 0.37, 1e-9);
    // No port needed for it, but a run without one is refused.
    EXPECT_EQ(runProgram({SLABCAST_LOAD_PATH, "--clients", "1"}, 30s).status, 2);
}

TEST(LoadTool, RefusesRemoteTargetsUnlessAllowed) {
    const auto run = runProgram({SLABCAST_LOAD_PATH, "--host", "192.0.2.1", "--port", "9"}, 20s);
    EXPECT_EQ(run.status, 2);
}

}  // namespace
}  // namespace slabcast::testing
