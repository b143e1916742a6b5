// What a router needs from slabcast-server, against the real process: /readyz, the volume in the
// handshake's URL (/stream?volume=ID: 404 with a reason for a volume the server does not hold, open
// must then name the same volume), and each volume's sessions in /metrics.

#include <chrono>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ServerProcess.hpp"
#include "TestClient.hpp"

namespace slabcast::testing {
namespace {

using namespace std::chrono_literals;

const std::vector<std::string> SERVER_ARGS = {"--backend",       "cpu",      "--volume",
                                              "phantom:32x32x8", "--volume", "phantom:40x40x8"};

TEST(VolumeUrlAndReadiness, ReadyzAnswersOnceVolumesAreResidentAndHealthzStaysLiveness) {
    ServerProcess server(SERVER_ARGS);
    ASSERT_GT(server.port(), 0);
    // The readiness line comes after the render service has started and uploaded every volume.
    const HttpReply ready = httpGet(server.port(), "/readyz");
    EXPECT_EQ(ready.status, 200);
    EXPECT_EQ(ready.body, "ready\n");
    EXPECT_EQ(httpGet(server.port(), "/healthz").body, "ok\n");
    EXPECT_NE(httpGet(server.port(), "/metrics").body.find("\nslabcast_ready 1\n"), std::string::npos);
}

TEST(VolumeUrlAndReadiness, AVolumeTheServerDoesNotHoldIsRefusedWith404AndAReason) {
    ServerProcess server(SERVER_ARGS);
    ASSERT_GT(server.port(), 0);
    const HttpReply other =
        httpRequest(server.port(), websocketUpgradeRequest("/stream?volume=elsewhere"), 5s);
    EXPECT_EQ(other.status, 404);
    EXPECT_NE(other.body.find("volume elsewhere is not held by this server"), std::string::npos)
        << other.body;
    // Not a catalogue id: refused without echoing it.
    const HttpReply odd =
        httpRequest(server.port(), websocketUpgradeRequest("/stream?volume=%3Cscript%3E"), 5s);
    EXPECT_EQ(odd.status, 404);
    EXPECT_EQ(odd.body.find("script"), std::string::npos) << odd.body;
    EXPECT_NE(odd.body.find("must be a catalogue id"), std::string::npos) << odd.body;
    // A volume it holds: the websocket opens.
    const HttpReply held =
        httpRequest(server.port(), websocketUpgradeRequest("/stream?volume=phantom-40x40x8"), 2s);
    EXPECT_EQ(held.status, 101);
}

TEST(VolumeUrlAndReadiness, OpenMustNameTheUrlsVolumeAndSessionsAreCountedByVolume) {
    ServerProcess server(SERVER_ARGS);
    ASSERT_GT(server.port(), 0);
    TestClient::Options options;
    options.path = "/stream?volume=phantom-40x40x8";
    std::string error;
    auto client = TestClient::connect(server.port(), options, &error);
    ASSERT_TRUE(client) << error;
    ASSERT_EQ(client->nextJson()->at("type"), "hello");
    client->sendJson({{"type", "open"}, {"volume", "phantom-32x32x8"}, {"seq", 7}});
    const auto refused = client->nextJson();
    ASSERT_TRUE(refused);
    EXPECT_EQ(refused->value("code", ""), "unknown_volume") << refused->dump();
    EXPECT_EQ(refused->value("seq", 0), 7);
    EXPECT_NE(refused->value("message", "").find("the volume the URL named (phantom-40x40x8)"),
              std::string::npos);

    client->sendJson({{"type", "open"},
                      {"volume", "phantom-40x40x8"},
                      {"view", {{"image", {{"width", 32}, {"height", 32}}}}}});
    const auto opened = client->nextJson();
    ASSERT_TRUE(opened);
    EXPECT_EQ(opened->at("type"), "opened");
    ASSERT_TRUE(client->nextPair());
    const std::string metrics = httpGet(server.port(), "/metrics").body;
    EXPECT_NE(metrics.find("slabcast_volume_sessions{volume=\"phantom-40x40x8\"} 1\n"), std::string::npos)
        << metrics;
    EXPECT_NE(metrics.find("slabcast_volume_sessions{volume=\"phantom-32x32x8\"} 0\n"), std::string::npos);
    EXPECT_NE(metrics.find("slabcast_volume_opens_total{volume=\"phantom-40x40x8\"} 1\n"), std::string::npos);

    // Without a volume in the URL, open chooses as before.
    auto free = TestClient::connect(server.port());
    ASSERT_TRUE(free);
    ASSERT_EQ(free->nextJson()->at("type"), "hello");
    free->sendJson({{"type", "open"},
                    {"volume", "phantom-32x32x8"},
                    {"view", {{"image", {{"width", 32}, {"height", 32}}}}}});
    EXPECT_EQ(free->nextJson()->at("type"), "opened");
}

}  // namespace
}  // namespace slabcast::testing
