// Faults against the real slabcast-server (a child process on 127.0.0.1, real lws clients), each
// ending in a clean error or a clean stop, never a torn or partial pair:
// - SIGTERM while pairs stream: every session gets a close (1001, with the reason) after whole
//   pairs; the process exits 0 and its log says why.
// - A catalogue file deleted, or made unreadable, after start: its open is answered with an error
//   that names the file, and the server goes on serving the others.
// - A GL context lost under a render worker (SLABCAST_FAULTS context_lost, server/session/
//   FaultInjection.hpp): the worker makes its renderer again and the client gets its pair, from
//   another worker or the new renderer; a context that stays lost ends in a clean error.
// - An encoder failure (SLABCAST_FAULTS encode_failure): the session gets an error for that seq and
//   its next pair; another session is served throughout.

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "IntegrationSupport.hpp"
#include "ServerProcess.hpp"

namespace slabcast::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

// A fresh folder under the temp dir, removed at the end.
struct TempDir {
    explicit TempDir(const std::string& name)
        : path(fs::temp_directory_path() / ("slabcast-" + name + "-" + std::to_string(getpid()))) {
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() {
        std::error_code ignored;
        fs::permissions(path, fs::perms::owner_all, fs::perm_options::add, ignored);
        fs::remove_all(path, ignored);
    }
    fs::path path;
};

std::string readFile(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// A small NRRD volume (16 x 16 x 8 int16, a ramp), written by hand: the loader reads it like any.
void writeSmallNrrd(const fs::path& path) {
    std::ofstream out(path, std::ios::binary);
    out << "NRRD0004\ntype: short\ndimension: 3\nsizes: 16 16 8\nspacings: 1 1 2\n"
           "kinds: domain domain domain\nendian: little\nencoding: raw\n\n";
    for (int i = 0; i < 16 * 16 * 8; ++i) {
        const int16_t hu = static_cast<int16_t>(-1000 + (i * 7) % 2000);
        out.write(reinterpret_cast<const char*>(&hu), sizeof hu);
    }
}

double metricValue(int port, const std::string& series) {
    const std::string body = httpGet(port, "/metrics").body;
    const std::string key = "\n" + series + " ";
    const auto at = body.find(key);
    if (at == std::string::npos) {
        ADD_FAILURE() << "no metric " << series;
        return -1;
    }
    return std::stod(body.substr(at + key.size()));
}

// slabcast_<name>{worker="N",device="..."} for worker N.
double workerMetric(int port, const std::string& name, int worker) {
    const std::string body = httpGet(port, "/metrics").body;
    std::smatch m;
    const std::regex line("\n" + name + "\\{worker=\"" + std::to_string(worker) +
                          "\",device=\"[^\"]*\"\\} (\\S+)");
    if (!std::regex_search(body, m, line)) {
        ADD_FAILURE() << "no metric " << name << " for worker " << worker;
        return -1;
    }
    return std::stod(m[1]);
}

// Raw final pairs only, so that every view is answered by exactly one render and one pair.
void askRawFinal(TestClient& client) {
    client.sendJson({{"type", "settings"}, {"encoding", "raw"}, {"interactive", false}});
}

// Reads until the pair for `seq`, failing on any error text; every pair read must decode whole.
void expectPairFor(TestClient& client, uint32_t seq) {
    std::vector<std::string> texts;
    auto pair = waitFinal(client, seq, nullptr, &texts, 60s);
    EXPECT_TRUE(pair) << "no final pair for seq " << seq;
    for (const std::string& t : texts) {
        EXPECT_EQ(t.find("\"error\""), std::string::npos) << t;
    }
}

TEST(Faults, SigtermWhileStreamingClosesEverySessionAfterWholePairsAndExitsZero) {
    TempDir dir("sigterm");
    ServerProcess::Options options;
    options.logPath = (dir.path / "server.log").string();
    ServerProcess server(
        {"--volume", SMALL_PHANTOM, "--backend", "cpu", "--log-level", "info", "--idle-final-ms", "20"},
        options);
    ASSERT_GT(server.port(), 0);
    std::vector<std::unique_ptr<TestClient>> clients;
    for (int i = 0; i < 3; ++i) {
        clients.push_back(TestClient::connect(server.port()));
        ASSERT_TRUE(clients.back());
        // Large raw pairs (2 x 256 KiB), so that a pair is likely in the socket when the signal comes.
        clients.back()->sendJson({{"type", "settings"}, {"encoding", "raw"}});
        openVolume(*clients.back());
        ASSERT_TRUE(clients.back()->nextPair(30s));
    }
    for (int seq = 1; seq <= 40; ++seq) {
        for (auto& c : clients) {
            c->sendJson({{"type", "view"},
                         {"seq", seq},
                         {"view", {{"image", {{"width", 512}, {"height", 512}}}, {"zoom", 1 + seq * 0.01}}}});
        }
    }
    ASSERT_TRUE(clients.front()->nextPair(30s)) << "streaming";
    EXPECT_EQ(server.stop(), 0);
    const std::string log = readFile(options.logPath);
    EXPECT_NE(log.find("signal 15: stopping"), std::string::npos) << log;
    EXPECT_NE(log.find("stopping (signal 15): closing 3 session(s) with 1001 going away"), std::string::npos)
        << log;
    for (auto& c : clients) {
        ASSERT_TRUE(c->waitClosed(10s));
        EXPECT_EQ(c->closeStatus(), 1001) << "a close frame, not a dropped socket";
        EXPECT_EQ(c->closeReason(), "server stopping: signal 15");
        EXPECT_FALSE(c->tornMessage());
        // Whatever pairs came before the close are whole.
        while (auto m = c->next(0ms)) {
            if (m->binary) {
                EXPECT_TRUE(proto::decodeFrame(m->data).hasValue()) << "a whole pair";
            }
        }
    }
}

TEST(Faults, ACatalogueFileDeletedOrUnreadableAfterStartIsACleanErrorAndTheOthersAreServed) {
    TempDir dir("vanishing");
    writeSmallNrrd(dir.path / "gone.nrrd");
    writeSmallNrrd(dir.path / "locked.nrrd");
    writeSmallNrrd(dir.path / "kept.nrrd");
    ServerProcess server({"--backend", "cpu", "--catalog", dir.path.string()});
    ASSERT_GT(server.port(), 0);

    fs::remove(dir.path / "gone.nrrd");
    fs::permissions(dir.path / "locked.nrrd", fs::perms::none);
    if (geteuid() == 0) {
        // Permissions do not stop root: a folder where the file was cannot be read as a volume either.
        fs::remove(dir.path / "locked.nrrd");
        fs::create_directory(dir.path / "locked.nrrd");
    }
    auto client = TestClient::connect(server.port());
    ASSERT_TRUE(client);
    askRawFinal(*client);
    const auto hello = client->nextJson();
    ASSERT_TRUE(hello);
    ASSERT_TRUE(client->nextJson());  // settings
    uint32_t seq = 1;
    for (const std::string name : {"gone", "locked"}) {
        const std::string id = volumeIdNamed(*hello, name);
        client->sendJson({{"type", "open"}, {"volume", id}, {"seq", seq}});
        auto opened = client->nextJson();
        ASSERT_TRUE(opened);
        EXPECT_EQ(opened->at("type"), "opened");
        auto error = client->nextJson(30s);
        ASSERT_TRUE(error) << id;
        ASSERT_EQ(error->at("type"), "error") << error->dump();
        EXPECT_EQ(error->value("seq", 0u), seq);
        const std::string message = error->at("message");
        EXPECT_NE(message.find(id), std::string::npos) << message;
        EXPECT_EQ(message.find(name + ".nrrd"), std::string::npos)
            << "the id, not the file name: " << message;
        EXPECT_EQ(message.find(dir.path.string()), std::string::npos) << "the server's folder is not told";
        ++seq;
    }
    EXPECT_EQ(httpGet(server.port(), "/healthz").status, 200);
    client->sendJson({{"type", "open"}, {"volume", volumeIdNamed(*hello, "kept")}, {"seq", seq}});
    expectPairFor(*client, seq);
    // Once resident, a volume is served from memory even if its file goes.
    fs::remove(dir.path / "kept.nrrd");
    client->sendJson({{"type", "view"}, {"seq", ++seq}, {"view", {{"zoom", 1.5}}}});
    expectPairFor(*client, seq);
    EXPECT_GE(metricValue(server.port(), "slabcast_volume_load_failures_total"), 2);
    EXPECT_EQ(server.stop(), 0);
}

// workers, backend
class ContextLost : public ::testing::TestWithParam<std::pair<int, std::string>> {};

TEST_P(ContextLost, TheWorkerMakesItsRendererAgainAndTheClientGetsItsPair) {
    const auto [workers, backend] = GetParam();
    TempDir dir("context-lost");
    ServerProcess::Options options;
    options.logPath = (dir.path / "server.log").string();
    // Worker 0's second render (the first view after the open) finds its context lost.
    options.environment = {{"SLABCAST_FAULTS", "context_lost=2@0"}};
    ServerProcess server(
        {"--volume", SMALL_PHANTOM, "--backend", backend, "--render-workers", std::to_string(workers)},
        options);
    ASSERT_GT(server.port(), 0);
    auto client = openRawFinalSession(server.port());
    ASSERT_TRUE(client);
    for (uint32_t seq = 1; seq <= 4; ++seq) {
        client->sendJson({{"type", "view"}, {"seq", seq}, {"view", {{"window", {{"level", 100.0 * seq}}}}}});
        expectPairFor(*client, seq);
    }
    // Worker 0 stays up (remade, not taken out), and counted the one failed render.
    EXPECT_EQ(workerMetric(server.port(), "slabcast_worker_up", 0), 1);
    EXPECT_EQ(workerMetric(server.port(), "slabcast_worker_failures_total", 0), 1);
    EXPECT_EQ(server.stop(), 0);
    const std::string log = readFile(options.logPath);
    EXPECT_NE(log.find("render worker 0: glReadPixels: GL_CONTEXT_LOST"), std::string::npos) << log;
    EXPECT_NE(log.find("making its renderer again"), std::string::npos) << log;
}

INSTANTIATE_TEST_SUITE_P(Workers, ContextLost,
                         ::testing::Values(std::pair<int, std::string>{1, "gl"},
                                           std::pair<int, std::string>{2, "cpu"}),
                         [](const auto& p) {
                             return std::to_string(p.param.first) + "Workers" + p.param.second;
                         });

TEST(Faults, AContextThatStaysLostEndsInACleanErrorAndTheServerStaysUp) {
    ServerProcess::Options options;
    options.environment = {{"SLABCAST_FAULTS", "context_lost=1@0x1000"}};
    ServerProcess server({"--volume", SMALL_PHANTOM, "--backend", "cpu"}, options);
    ASSERT_GT(server.port(), 0);
    auto client = TestClient::connect(server.port());
    ASSERT_TRUE(client);
    askRawFinal(*client);
    openVolume(*client);
    int pairs = 0;
    auto error = client->nextJson(60s, &pairs);
    ASSERT_TRUE(error);
    EXPECT_EQ(error->at("type"), "error") << error->dump();
    EXPECT_EQ(error->at("code"), "backend_error") << error->dump();
    EXPECT_EQ(pairs, 0);
    // Views after it are told too (no worker is left), and the process serves HTTP and handshakes.
    for (uint32_t seq = 1; seq <= 3; ++seq) {
        client->sendJson({{"type", "view"}, {"seq", seq}, {"view", {{"zoom", 1 + seq * 0.1}}}});
        auto e = client->nextJson(60s, &pairs);
        ASSERT_TRUE(e);
        EXPECT_EQ(e->value("code", ""), "backend_error") << e->dump();
    }
    EXPECT_EQ(pairs, 0) << "no partial or stale pair";
    EXPECT_EQ(httpGet(server.port(), "/healthz").status, 200);
    auto other = TestClient::connect(server.port());
    ASSERT_TRUE(other);
    EXPECT_TRUE(other->nextJson());
    EXPECT_EQ(server.stop(), 0);
}

TEST(Faults, AnEncoderFailureIsAnErrorForThatSeqAndTheServerGoesOn) {
    ServerProcess::Options options;
    // The open's pair is the first encoding; the view of seq 1 the second.
    options.environment = {{"SLABCAST_FAULTS", "encode_failure=2"}};
    ServerProcess server({"--volume", SMALL_PHANTOM, "--backend", "reference"}, options);
    ASSERT_GT(server.port(), 0);
    auto client = openRawFinalSession(server.port());
    ASSERT_TRUE(client);
    client->sendJson({{"type", "view"}, {"seq", 1}, {"view", {{"zoom", 1.25}}}});
    int pairs = 0;
    auto error = client->nextJson(60s, &pairs);
    ASSERT_TRUE(error);
    EXPECT_EQ(pairs, 0) << "no pair for a failed encoding";
    EXPECT_EQ(error->at("type"), "error") << error->dump();
    EXPECT_EQ(error->value("seq", 0), 1);
    EXPECT_NE(error->value("message", "").find("encoder failed"), std::string::npos) << error->dump();
    // The same session goes on, and another is served.
    client->sendJson({{"type", "view"}, {"seq", 2}, {"view", {{"zoom", 1.5}}}});
    expectPairFor(*client, 2);
    auto other = openRawFinalSession(server.port());
    EXPECT_TRUE(other);
    client->sendJson({{"type", "stats"}});
    auto stats = client->nextJson();
    ASSERT_TRUE(stats);
    EXPECT_EQ(stats->value("errors", 0), 1);
    EXPECT_EQ(server.stop(), 0);
}

}  // namespace
}  // namespace slabcast::testing
