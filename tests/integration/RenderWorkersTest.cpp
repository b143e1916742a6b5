// slabcast-server with two render workers, and its lazy catalogue: real server processes on
// 127.0.0.1, real clients (slabcast-load, which checks every pair, and TestClient).
//
// - Two load testers on two volumes at once: every pair right (slabcast-load's checks: frames that
//   decode, seqs sent and in order, sizes, bytes equal across clients of the same state), and both
//   workers rendered, per /metrics; for cpu and for gl (two contexts on llvmpipe here).
// - --devices all: a worker on each EGL device listed (Mesa's software device here), named in /metrics.
// - A catalogue with a file that cannot be loaded: the server starts, lists it, loads nothing until
//   an open, answers the open of the bad one with an error naming the file, and serves the others.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <thread>

#include <gtest/gtest.h>

#include "IntegrationSupport.hpp"
#include "ServerProcess.hpp"
#include "render/gl/EglContext.hpp"

namespace slabcast::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

// slabcast_worker_<name>{worker="N",device="..."} V, by worker.
std::map<int, double> perWorker(const std::string& metrics, const std::string& name) {
    std::map<int, double> out;
    const std::regex line("\n" + name + "\\{worker=\"(\\d+)\",device=\"[^\"]*\"\\} ([0-9.e+-]+)");
    for (auto it = std::sregex_iterator(metrics.begin(), metrics.end(), line); it != std::sregex_iterator();
         ++it) {
        out[std::stoi((*it)[1])] = std::stod((*it)[2]);
    }
    return out;
}

double metric(const std::string& metrics, const std::string& name) {
    std::smatch m;
    if (std::regex_search(metrics, m, std::regex("\n" + name + " ([0-9.e+-]+)"))) {
        return std::stod(m[1]);
    }
    ADD_FAILURE() << "no metric " << name;
    return -1;
}

ProgramResult loadRun(int port, const std::string& volume) {
    return runProgram({SLABCAST_LOAD_PATH,
                       "--port",
                       std::to_string(port),
                       "--volume",
                       volume,
                       "--clients",
                       "2",
                       "--rate",
                       "40",
                       "--duration",
                       "2",
                       "--count",
                       "60",
                       "--width",
                       "48",
                       "--height",
                       "48",
                       "--stagger",
                       "0",
                       "--script",
                       "reading-room"},
                      120s);
}

// slabcast-load checks each interactive pair's size against its setting's scale; a refined setting
// (full size, its scale the coarse grid's) once read as "wrong pairs", fixed or from a measured
// ladder. Both ways here: a fixed s4r8, and a ladder whose only interactive step is s4r8 with a target
// that only it can meet.
TEST(LoadTester, RefinedInteractivePairsAreFullSizeAndNotWrong) {
    const auto runRotate = [](int port) {
        return runProgram(
            {SLABCAST_LOAD_PATH, "--port", std::to_string(port), "--volume", SMALL_PHANTOM_ID, "--rate", "40",
             "--duration", "1.5", "--count", "40", "--width", "64", "--height", "64", "--script", "rotate"},
            120s);
    };
    {
        ServerProcess server({"--backend", "cpu", "--volume", SMALL_PHANTOM, "--interactive-scale", "4",
                              "--interactive-refine-counts", "8"});
        ASSERT_GT(server.port(), 0);
        const ProgramResult run = runRotate(server.port());
        EXPECT_EQ(run.status, 0) << run.out;
        EXPECT_NE(run.out.find("wrong pairs 0, unanswered commands 0, errors 0"), std::string::npos)
            << run.out;
        EXPECT_EQ(server.stop(), 0);
    }
    const std::filesystem::path ladder = std::filesystem::temp_directory_path() /
                                         ("slabcast-refined-ladder-" + std::to_string(::getpid()) + ".json");
    const auto row = [](int scale, int counts, double speedup, double mean) {
        return json{{"variant", "cpu"},
                    {"encoding", "raw"},
                    {"bits", 8},
                    {"scale", scale},
                    {"plane_step", 1},
                    {"refine_counts", counts},
                    {"on_front", true},
                    {"speedup", speedup},
                    {"error", {{"mean_abs_counts", mean}, {"max_counts", mean * 10}, {"psnr_db", 40.0}}}};
    };
    std::ofstream(ladder) << json{{"settings", {row(1, 0, 1.0, 0.0), row(4, 8, 50.0, 0.4)}}}.dump();
    {
        ServerProcess server({"--backend", "cpu", "--volume", SMALL_PHANTOM, "--quality-ladder",
                              ladder.string(), "--interactive-target-ms", "1"});
        ASSERT_GT(server.port(), 0);
        const ProgramResult run = runRotate(server.port());
        EXPECT_EQ(run.status, 0) << run.out;
        EXPECT_NE(run.out.find("wrong pairs 0, unanswered commands 0, errors 0"), std::string::npos)
            << run.out;
        const auto metrics = httpGet(server.port(), "/metrics").body;
        EXPECT_NE(metrics.find("slabcast_interactive_pairs_total{setting=\"s4r8\"} "), std::string::npos)
            << metrics;
        EXPECT_EQ(metrics.find("slabcast_interactive_pairs_total{setting=\"s4r8\"} 0\n"), std::string::npos)
            << "no refined pair was sent: " << metrics;
        EXPECT_EQ(server.stop(), 0);
    }
    std::filesystem::remove(ladder);
}

class RenderWorkers : public ::testing::TestWithParam<std::string> {};

TEST_P(RenderWorkers, TwoClientsOnDifferentVolumesRenderOnDifferentWorkers) {
    ServerProcess server({"--backend", GetParam(), "--render-workers", "2", "--volume", SMALL_PHANTOM,
                          "--volume", "phantom:48x40x12:7"});
    ASSERT_GT(server.port(), 0);
    const auto before = httpGet(server.port(), "/metrics").body;
    EXPECT_EQ(perWorker(before, "slabcast_worker_up"), (std::map<int, double>{{0, 1}, {1, 1}}));

    ProgramResult a, b;
    std::thread other([&] { b = loadRun(server.port(), "phantom-48x40x12-7"); });
    a = loadRun(server.port(), SMALL_PHANTOM_ID);
    other.join();
    for (const auto* run : {&a, &b}) {
        EXPECT_EQ(run->status, 0) << run->out;
        EXPECT_NE(run->out.find("wrong pairs 0, unanswered commands 0, errors 0"), std::string::npos)
            << run->out;
    }
    const auto after = httpGet(server.port(), "/metrics").body;
    const auto renders = perWorker(after, "slabcast_worker_renders_total");
    ASSERT_EQ(renders.size(), 2u) << after;
    EXPECT_GT(renders.at(0), 0) << after;
    EXPECT_GT(renders.at(1), 0) << after;
    EXPECT_EQ(renders.at(0) + renders.at(1), metric(after, "slabcast_renders_total"));
    // Each worker holds only its volume: the two phantoms differ in size.
    const auto resident = perWorker(after, "slabcast_worker_resident_bytes");
    ASSERT_EQ(resident.size(), 2u);
    const double small = 64.0 * 64 * 16 * 2, other48 = 48.0 * 40 * 12 * 2;
    EXPECT_TRUE((resident.at(0) == small && resident.at(1) == other48) ||
                (resident.at(0) == other48 && resident.at(1) == small))
        << after;
    EXPECT_GT(perWorker(after, "slabcast_worker_busy_seconds_total").at(0), 0);
    EXPECT_EQ(server.stop(), 0);
}

INSTANTIATE_TEST_SUITE_P(Backends, RenderWorkers, ::testing::Values("cpu", "gl"),
                         [](const auto& p) { return p.param; });

TEST(RenderWorkerDevices, DevicesAllRunsAWorkerOnEachListedEglDevice) {
    auto devices = render::gl::listEglDevices();
    if (!devices || devices->empty()) {
        GTEST_SKIP() << "no EGL device listed here: " << (devices ? "none" : devices.error().message);
    }
    ServerProcess server({"--backend", "gl", "--devices", "all", "--volume", SMALL_PHANTOM});
    ASSERT_GT(server.port(), 0);
    const auto metrics = httpGet(server.port(), "/metrics").body;
    // One worker per device, labelled with the device's index and name.
    EXPECT_EQ(perWorker(metrics, "slabcast_worker_up").size(), devices->size()) << metrics;
    const std::string label =
        "slabcast_worker_up{worker=\"0\",device=\"egl0 " + devices->front().name + "\"} 1";
    EXPECT_NE(metrics.find(label), std::string::npos) << metrics;
    auto client = TestClient::connect(server.port());
    ASSERT_TRUE(client);
    client->sendJson({{"type", "settings"}, {"encoding", "raw"}, {"interactive", false}});
    openVolume(*client);
    EXPECT_TRUE(waitFinal(*client, 0));
    EXPECT_EQ(server.stop(), 0);
}

TEST(LazyCatalogue, AVolumeThatFailsToLoadAnswersOpenWithAnErrorAndTheOthersAreServed) {
    const auto dir =
        std::filesystem::temp_directory_path() / ("slabcast-catalogue-" + std::to_string(getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    {
        // A NIfTI-1 header's size field must be 348: this one is garbage from the first byte.
        std::ofstream bad(dir / "broken.nii", std::ios::binary);
        for (int i = 0; i < 600; ++i) {
            bad.put(static_cast<char>((i * 37) & 0xff));
        }
    }
    const auto ct5n =
        std::filesystem::path(SLABCAST_TEST_DATA_DIR) / "pydicom/test_files/dicomdirtests/98892001/CT5N";
    const bool haveDicom = std::filesystem::is_directory(ct5n);
    if (haveDicom) {
        std::filesystem::create_directory_symlink(ct5n, dir / "ct5n");
    }
    ServerProcess server(
        {"--backend", "cpu", "--render-workers", "2", "--volume", SMALL_PHANTOM, "--catalog", dir.string()});
    ASSERT_GT(server.port(), 0);
    // Listed, not loaded: only the --volume was read at start.
    EXPECT_EQ(metric(httpGet(server.port(), "/metrics").body, "slabcast_volume_loads_total"), 1);

    auto client = TestClient::connect(server.port());
    ASSERT_TRUE(client);
    auto hello = client->nextJson();
    ASSERT_TRUE(hello);
    std::map<std::string, json> listed;
    for (const auto& v : hello->at("volumes")) {
        listed[v.at("id")] = v;
    }
    const std::string broken = volumeIdNamed(*hello, "broken");
    ASSERT_TRUE(listed.count(broken)) << hello->dump();
    EXPECT_EQ(broken.find("broken"), std::string::npos) << "a file's id is opaque";
    EXPECT_EQ(listed.at(broken).at("resident"), false);
    EXPECT_EQ(listed.at(SMALL_PHANTOM_ID).at("resident"), true);
    EXPECT_EQ(listed.at(SMALL_PHANTOM_ID).at("dims"), json::array({64, 64, 16}));

    client->sendJson({{"type", "open"}, {"volume", broken}, {"seq", 5}});
    auto opened = client->nextJson();
    ASSERT_TRUE(opened);
    EXPECT_EQ(opened->at("type"), "opened");
    auto error = client->nextJson();
    ASSERT_TRUE(error);
    ASSERT_EQ(error->at("type"), "error") << error->dump();
    const std::string code = error->at("code");
    EXPECT_TRUE(code == "corrupt_data" || code == "io_error" || code == "unsupported") << error->dump();
    const std::string message = error->at("message");
    EXPECT_NE(message.find(broken), std::string::npos) << message;
    EXPECT_EQ(message.find(dir.string()), std::string::npos)
        << "the server's folder is not told: " << message;
    EXPECT_EQ(message.find("broken.nii"), std::string::npos)
        << "nor the file's name, but its id: " << message;
    EXPECT_EQ(error->value("seq", 0), 5);

    // The server is up and serves the others, on the same connection and on another.
    EXPECT_EQ(httpGet(server.port(), "/healthz").status, 200);
    client->sendJson({{"type", "settings"}, {"encoding", "raw"}, {"interactive", false}});
    client->sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}, {"seq", 6}});
    EXPECT_TRUE(waitFinal(*client, 6));
    if (haveDicom) {
        auto second = TestClient::connect(server.port());
        ASSERT_TRUE(second);
        second->sendJson({{"type", "settings"}, {"encoding", "raw"}, {"interactive", false}});
        openVolume(*second, volumeIdNamed(*hello, "ct5n"));
        auto pair = waitFinal(*second, 0);
        ASSERT_TRUE(pair);
        const auto metrics = httpGet(server.port(), "/metrics").body;
        EXPECT_EQ(metric(metrics, "slabcast_volume_loads_total"), 2);  // the phantom and ct5n
        EXPECT_GE(metric(metrics, "slabcast_volume_load_failures_total"), 1);
    }
    EXPECT_EQ(server.stop(), 0);
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace slabcast::testing
