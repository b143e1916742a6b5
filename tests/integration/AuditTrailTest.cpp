// Named access and the audit trail against the real server: /metrics answers bearers of a token
// only (health probes stay open); a refused handshake, an open and a close are JSON lines naming the
// token's name, the peer and the volume id, never a token or a path; an audit log that cannot be
// written refuses sessions (503) and /readyz says why; rotation by copytruncate and by move + SIGHUP
// under 50 opens a second loses no line; a bad token file is refused at start with its line number
// and on SIGHUP while the old tokens stay in force.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "IntegrationSupport.hpp"
#include "ScratchDir.hpp"
#include "ServerProcess.hpp"
#include "TestClient.hpp"

namespace slabcast::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr const char* ALICE = "alice-Audit-7f3e";
constexpr const char* BOB = "bob-Audit-91c2";

class AuditTrailTest : public ::testing::Test {
  protected:
    void SetUp() override {
        writeTokens(std::string("# reading room\nalice:") + ALICE + "\nbob:" + BOB + "\n");
    }

    void writeTokens(const std::string& text) const {
        const fs::path tmp = mDir / "tokens.new";
        std::ofstream(tmp) << text;
        fs::permissions(tmp, fs::perms::owner_read | fs::perms::owner_write);
        fs::rename(tmp, mDir / "tokens");
    }
    std::vector<std::string> serverArgs(const std::string& auditLog) const {
        return {"--volume",    SMALL_PHANTOM, "--backend", "cpu", "--token-file", (mDir / "tokens").string(),
                "--audit-log", auditLog};
    }
    static TestClient::Options withToken(const std::string& token) {
        TestClient::Options o;
        o.subprotocols = "slabcast, slabcast.token." + token;
        return o;
    }
    // Every line of the files, parsed; the test fails on a torn line, a token or a path.
    std::vector<json> lines(const std::vector<fs::path>& files) const {
        std::vector<json> out;
        for (const auto& f : files) {
            std::ifstream in(f);
            for (std::string line; std::getline(in, line);) {
                EXPECT_EQ(line.find(ALICE), std::string::npos) << "a token in the audit log";
                EXPECT_EQ(line.find(BOB), std::string::npos) << "a token in the audit log";
                EXPECT_EQ(line.find(mDir.string()), std::string::npos) << "a path in the audit log";
                out.push_back(json::parse(line));
            }
        }
        return out;
    }
    // Waits (bounded) until the log holds an event of this kind.
    bool waitForEvent(const fs::path& log, const std::string& event,
                      std::chrono::milliseconds timeout = 10s) {
        const auto deadline = Clock::now() + timeout;
        while (Clock::now() < deadline) {
            for (const auto& l : lines({log})) {
                if (l.value("event", "") == event) {
                    return true;
                }
            }
            std::this_thread::sleep_for(20ms);  // polling a file: nothing to wait on
        }
        return false;
    }

    slabcast::testing::ScratchDir mScratch{"audit-trail"};
    const fs::path mDir = mScratch.path();
};

TEST_F(AuditTrailTest, MetricsNeedABearerTokenAndTheLogNamesWhoOpenedWhat) {
    const fs::path log = mDir / "audit.log";
    ServerProcess server(serverArgs(log.string()));
    ASSERT_GT(server.port(), 0);
    EXPECT_EQ(httpGet(server.port(), "/metrics").status, 401);
    EXPECT_EQ(httpGetBearer(server.port(), "/metrics", "not-a-token").status, 401);
    EXPECT_EQ(httpGetBearer(server.port(), "/metrics", BOB).status, 200);
    EXPECT_EQ(httpGet(server.port(), "/healthz").status, 200);
    EXPECT_EQ(httpGet(server.port(), "/readyz").status, 200);

    std::string error;
    EXPECT_FALSE(TestClient::connect(server.port(), withToken("wrong"), &error));
    {
        auto client = TestClient::connect(server.port(), withToken(ALICE), &error);
        ASSERT_TRUE(client) << error;
        openVolume(*client);
        ASSERT_TRUE(client->nextPair());
    }
    ASSERT_TRUE(waitForEvent(log, "close"));
    const auto all = lines({log});
    ASSERT_EQ(all.size(), 4u) << all.size() << " lines";
    EXPECT_EQ(all[0].at("event"), "connect");
    EXPECT_EQ(all[0].at("status"), 401);
    EXPECT_EQ(all[0].at("peer"), "127.0.0.1");
    EXPECT_EQ(all[1].at("event"), "connect");
    EXPECT_EQ(all[1].at("status"), 101);
    EXPECT_EQ(all[2].at("event"), "open");
    EXPECT_EQ(all[2].at("volume"), SMALL_PHANTOM_ID);
    EXPECT_EQ(all[3].at("event"), "close");
    EXPECT_GE(all[3].at("pairs_sent").get<int>(), 1);
    for (std::size_t i = 1; i < all.size(); ++i) {
        EXPECT_EQ(all[i].at("identity"), "alice");
        EXPECT_EQ(all[i].at("peer"), "127.0.0.1");
        EXPECT_EQ(all[i].at("session"), all[1].at("session"));
    }
    const std::string metrics = httpGetBearer(server.port(), "/metrics", ALICE).body;
    EXPECT_NE(metrics.find("slabcast_identity_opens_total{identity=\"alice\"} 1"), std::string::npos)
        << metrics;
}

TEST_F(AuditTrailTest, AnAuditLogThatCannotBeWrittenRefusesSessionsAndReadyzSaysWhy) {
    ServerProcess server(serverArgs("/dev/full"));
    ASSERT_GT(server.port(), 0);
    std::string error;
    EXPECT_FALSE(TestClient::connect(server.port(), withToken(ALICE), &error));
    const HttpReply raw = httpRequest(
        server.port(), websocketUpgradeRequest("/stream", std::string("slabcast, slabcast.token.") + ALICE));
    EXPECT_EQ(raw.status, 503);
    EXPECT_NE(raw.body.find("audit log unavailable"), std::string::npos) << raw.body;
    const HttpReply ready = httpGet(server.port(), "/readyz");
    EXPECT_EQ(ready.status, 503);
    EXPECT_NE(ready.body.find("audit log /dev/full"), std::string::npos) << ready.body;
    EXPECT_EQ(httpGet(server.port(), "/healthz").status, 200) << "alive, but not ready";
}

TEST_F(AuditTrailTest, RotationByCopyTruncateAndBySighupLosesNoLineUnderFiftyOpensASecond) {
    const fs::path log = mDir / "audit.log";
    ServerProcess server(serverArgs(log.string()));
    ASSERT_GT(server.port(), 0);
    std::atomic<int> opened{0};
    std::atomic<bool> stop{false};
    // 50 sessions a second, each connect, open, first pair, close: three lines each.
    std::thread load([&] {
        auto next = Clock::now();
        const auto end = Clock::now() + 4s;
        while (!stop && Clock::now() < end) {
            auto client = TestClient::connect(server.port(), withToken(BOB));
            if (client) {
                auto hello = client->nextJson(5s);
                client->sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}});
                auto reply = client->nextJson(5s);
                if (hello && reply && reply->value("type", "") == "opened") {
                    opened++;
                }
            }
            next += 20ms;
            std::this_thread::sleep_until(next);  // pacing the load, not synchronising
        }
    });
    std::this_thread::sleep_for(1s);
    // logrotate copytruncate: copy, then truncate in place.
    fs::copy_file(log, mDir / "audit.log.1");
    fs::resize_file(log, 0);
    std::this_thread::sleep_for(1s);
    // logrotate create: move, then SIGHUP so that the server opens a new file.
    fs::rename(log, mDir / "audit.log.2");
    ASSERT_EQ(::kill(server.pid(), SIGHUP), 0);
    load.join();
    ASSERT_GT(opened.load(), 50) << "the load did not run";
    // The last close lines come after the clients went: wait until every open has its close.
    const std::vector<fs::path> files{mDir / "audit.log.1", mDir / "audit.log.2", log};
    const auto deadline = Clock::now() + 15s;
    std::set<uint64_t> seqs;
    int opens = 0;
    int closes = 0;
    while (Clock::now() < deadline) {
        seqs.clear();
        std::set<std::string> openSessions;
        std::set<std::string> closedSessions;
        std::vector<fs::path> present;
        std::copy_if(files.begin(), files.end(), std::back_inserter(present),
                     [](const fs::path& f) { return fs::exists(f); });
        for (const auto& l : lines(present)) {
            seqs.insert(l.at("seq").get<uint64_t>());
            if (l.at("event") == "open") {
                openSessions.insert(l.at("session"));
            } else if (l.at("event") == "close") {
                closedSessions.insert(l.at("session"));
            }
        }
        opens = static_cast<int>(openSessions.size());
        closes = static_cast<int>(closedSessions.size());
        if (opens >= opened.load() && closes >= opens) {
            break;
        }
        std::this_thread::sleep_for(50ms);
    }
    EXPECT_EQ(opens, opened.load()) << "every open the clients saw is in the log";
    EXPECT_GE(closes, opens);
    ASSERT_FALSE(seqs.empty());
    EXPECT_EQ(*seqs.begin(), 1u);
    EXPECT_EQ(seqs.size(), *seqs.rbegin()) << "no seq is missing from the rotated files and the new one";
    std::cout << "audit rotation: " << opened.load() << " sessions opened in 4 s, " << seqs.size()
              << " lines, none lost\n";
}

TEST_F(AuditTrailTest, ABadTokenFileIsRefusedAtStartAndOnSighupWhileTheOldTokensStay) {
    // At start: the line number, never the token.
    writeTokens(std::string("alice:") + ALICE + "\nalice:" + BOB + "\n");
    const auto duplicate = runProgram({"/bin/sh", "-c",
                                       ServerProcess::serverPath() + " --port 0 --token-file " +
                                           (mDir / "tokens").string() + " --volume phantom:32x32x8 2>&1"},
                                      30s);
    EXPECT_EQ(duplicate.status, 2) << duplicate.out;
    EXPECT_NE(duplicate.out.find("line 2: the name alice is given twice"), std::string::npos)
        << duplicate.out;
    EXPECT_EQ(duplicate.out.find(BOB), std::string::npos) << "a token on the console";
    writeTokens(std::string("alice:") + ALICE + "\n");
    fs::permissions(mDir / "tokens", fs::perms::others_read, fs::perm_options::add);
    const auto readable = runProgram({"/bin/sh", "-c",
                                      ServerProcess::serverPath() + " --port 0 --token-file " +
                                          (mDir / "tokens").string() + " --volume phantom:32x32x8 2>&1"},
                                     30s);
    EXPECT_EQ(readable.status, 2) << readable.out;
    EXPECT_NE(readable.out.find("others may read"), std::string::npos) << readable.out;

    // On SIGHUP: a bad file leaves the tokens in force; a good one replaces them.
    writeTokens(std::string("alice:") + ALICE + "\n");
    const fs::path log = mDir / "audit.log";
    ServerProcess server(serverArgs(log.string()));
    ASSERT_GT(server.port(), 0);
    writeTokens("carol:carol-Audit-1\nthis line has spaces\n");
    ASSERT_EQ(::kill(server.pid(), SIGHUP), 0);
    ASSERT_TRUE(waitForEvent(log, "token_reload"));
    EXPECT_TRUE(TestClient::connect(server.port(), withToken(ALICE))) << "the old token still works";
    EXPECT_FALSE(TestClient::connect(server.port(), withToken("carol-Audit-1")));
    writeTokens("carol:carol-Audit-1\n");
    ASSERT_EQ(::kill(server.pid(), SIGHUP), 0);
    const auto deadline = Clock::now() + 10s;
    std::unique_ptr<TestClient> carol;
    while (!carol && Clock::now() < deadline) {
        carol = TestClient::connect(server.port(), withToken("carol-Audit-1"), nullptr, 2s);
    }
    EXPECT_TRUE(carol) << "the new token works once the file is re-read";
    carol.reset();
    EXPECT_FALSE(TestClient::connect(server.port(), withToken(ALICE))) << "and the removed one no longer";
    std::vector<std::string> results;
    for (const auto& l : lines({log})) {
        if (l.at("event") == "token_reload") {
            results.push_back(l.at("result"));
            if (l.at("result") == "refused") {
                EXPECT_NE(l.at("reason").get<std::string>().find("line 2"), std::string::npos) << l.dump();
            }
        }
    }
    EXPECT_EQ(results, (std::vector<std::string>{"refused", "ok"}));
}

}  // namespace
}  // namespace slabcast::testing
