// slabcast-server end to end: a real server process on 127.0.0.1 (reference backend, a small
// phantom, small images) and real libwebsockets clients.

#include <signal.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>

#include <gtest/gtest.h>

#include "HandshakeStorm.hpp"
#include "IntegrationSupport.hpp"
#include "ServerProcess.hpp"
#include "slabcast/payload/ImageDecoder.hpp"

namespace slabcast::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

const std::vector<std::string> BASE_ARGS = {"--volume", SMALL_PHANTOM, "--backend", "reference"};

std::vector<std::string> withArgs(std::vector<std::string> extra) {
    std::vector<std::string> a = BASE_ARGS;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
}

const json SMALL_VIEW = {{"image", {{"width", 48}, {"height", 40}}}};

uint64_t metric(int port, const std::string& name, const std::string& token = "") {
    const auto reply = token.empty() ? httpGet(port, "/metrics") : httpGetBearer(port, "/metrics", token);
    std::smatch m;
    if (std::regex_search(reply.body, m, std::regex("\n" + name + " (\\d+)"))) {
        return std::stoull(m[1]);
    }
    ADD_FAILURE() << "no metric " << name;
    return 0;
}

TEST(StreamServer, HelloDescribesTheServer) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    auto client = TestClient::connect(server.port());
    ASSERT_TRUE(client);
    auto hello = client->nextJson();
    ASSERT_TRUE(hello);
    EXPECT_EQ(hello->at("type"), "hello");
    EXPECT_EQ(hello->at("protocol"), "slabcast");
    EXPECT_EQ(hello->at("protocol_version"), 1);
    EXPECT_TRUE(hello->at("server_version").is_string());
    EXPECT_EQ(hello->at("backend"), "reference");
    ASSERT_EQ(hello->at("volumes").size(), 1u);
    const json& v = hello->at("volumes")[0];
    EXPECT_EQ(v.at("id"), SMALL_PHANTOM_ID);
    EXPECT_EQ(v.at("dims"), json::array({64, 64, 16}));
    EXPECT_EQ(v.at("modality"), "CT");
    EXPECT_TRUE(v.at("spacing_mm").is_array());
    EXPECT_FALSE(v.contains("path"));
    EXPECT_GT(hello->at("limits").at("max_sessions").get<int>(), 0);
    EXPECT_GT(hello->at("presets").size(), 4u);
    EXPECT_EQ(hello->at("encodings").size(), 7u);
    EXPECT_EQ(hello->at("encodings").at(6), "jpeg_ls");
    EXPECT_EQ(hello->at("encodings").at(5), "h264");  // listed, so a client can offer it
    // /metrics names the backend and the renderer too.
    EXPECT_NE(httpGet(server.port(), "/metrics")
                  .body.find("\nslabcast_renderer_info{backend=\"reference\",renderer=\"reference\"} 1\n"),
              std::string::npos);
}

// With no --backend the server probes the backends (auto) and renders with the fastest that passed
// its check: the CPU renderer on a machine without a GPU. hello, the readiness line and /metrics name
// the same renderer.
TEST(StreamServer, DefaultBackendIsTheProbesChoiceAndNamedEverywhere) {
    ServerProcess server({"--volume", SMALL_PHANTOM});
    ASSERT_GT(server.port(), 0);
    auto client = TestClient::connect(server.port());
    ASSERT_TRUE(client);
    auto hello = client->nextJson();
    ASSERT_TRUE(hello);
    const std::string name = hello->at("backend");
    const std::string backend = name.rfind("gl-", 0) == 0 ? "gl" : name.substr(0, name.find(' '));
    EXPECT_TRUE(backend == "cpu" || backend == "gl") << name;
    EXPECT_NE(server.readyLine().find("backend=\"" + name + "\""), std::string::npos) << server.readyLine();
    const std::string metrics = httpGet(server.port(), "/metrics").body;
    EXPECT_NE(metrics.find("# TYPE slabcast_renderer_info gauge\nslabcast_renderer_info{backend=\"" +
                           backend + "\",renderer=\"" + name + "\"} 1\n"),
              std::string::npos)
        << metrics;
    // It renders (a second session: openVolume reads the hello itself).
    auto second = connectAndOpen(server.port());
    ASSERT_TRUE(second);
    EXPECT_TRUE(waitFinal(*second, 0));
}

TEST(StreamServer, RawPairIsBitIdenticalToTheRenderer) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    auto client = openRawFinalSession(server.port());
    ASSERT_TRUE(client);  // the pair of the default view at open

    ExpectedRenders expected;
    const json patch = {{"image", {{"width", 48}, {"height", 40}, {"bits", 16}}},
                        {"rotation", {{"x_deg", 20}, {"y_deg", -15}}},
                        {"slab", {{"thickness_mm", 12}}},
                        {"window", {{"level", 40}, {"width", 400}}}};
    client->sendJson({{"type", "view"}, {"seq", 7}, {"view", patch}});
    auto pair = waitFinal(*client, 7);
    ASSERT_TRUE(pair);
    EXPECT_EQ(pair->header.encoding, proto::Encoding::Raw);
    EXPECT_EQ(pair->header.width, 48u);
    EXPECT_EQ(pair->header.height, 40u);
    EXPECT_EQ(pair->header.bits, 16);
    const auto want = expected.render(viewFrom(patch));
    EXPECT_EQ(pair->images.left.pixels, want.left.pixels);
    EXPECT_EQ(pair->images.right.pixels, want.right.pixels);
    EXPECT_NE(pair->images.left.pixels, pair->images.right.pixels);  // parallax 1 degree: two eyes
}

// The same view through slabcast-server (GL backend, raw encoding) and slabcast-render (GL backend,
// 16-bit PNG files) gives the same pixels.
TEST(StreamServer, RawPairIsBitIdenticalToSlabcastRender) {
    ServerProcess server({"--volume", SMALL_PHANTOM, "--backend", "gl"});
    if (server.port() == 0) {
        GTEST_SKIP() << "slabcast-server could not start with the GL backend here";
    }
    auto client = TestClient::connect(server.port());
    ASSERT_TRUE(client);
    client->sendJson({{"type", "settings"}, {"encoding", "raw"}, {"interactive", false}});
    openVolume(*client);
    const json patch = {{"image", {{"width", 56}, {"height", 44}, {"bits", 16}}},
                        {"rotation", {{"x_deg", -12}, {"y_deg", 25}}},
                        {"slab", {{"thickness_mm", 9}}},
                        {"mode", "mean"},
                        {"window", {{"level", 0}, {"width", 800}}}};
    client->sendJson({{"type", "view"}, {"seq", 3}, {"view", patch}});
    auto pair = waitFinal(*client, 3);
    ASSERT_TRUE(pair);
    const auto dir = std::filesystem::temp_directory_path();
    const auto left = dir / ("slabcast-render-left-" + std::to_string(getpid()) + ".png");
    const auto right = dir / ("slabcast-render-right-" + std::to_string(getpid()) + ".png");
    const auto run = runProgram({SLABCAST_RENDER_PATH, "--volume", SMALL_PHANTOM, "--backend", "gl", "--view",
                                 patch.dump(), "--left", left.string(), "--right", right.string(), "--quiet"},
                                120s);
    ASSERT_EQ(run.status, 0) << run.out;
    for (const auto& [file, image] :
         {std::pair{left, &pair->images.left}, std::pair{right, &pair->images.right}}) {
        std::ifstream in(file, std::ios::binary);
        const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                         std::istreambuf_iterator<char>());
        auto png = payload::ImageDecoder::decode(bytes, proto::Encoding::Png, 56, 44, 16);
        ASSERT_TRUE(png.hasValue()) << png.error().message;
        EXPECT_EQ(png->pixels, image->pixels) << file;
        std::filesystem::remove(file);
    }
}

TEST(StreamServer, LosslessEncodingsDecodeToTheRawImages) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    auto client = connectAndOpen(server.port());
    ASSERT_TRUE(client);
    ExpectedRenders expected;
    uint32_t seq = 1;
    for (const char* encoding : {"zstd", "zstd_delta", "png", "jpeg"}) {
        for (int bits : {8, 16}) {
            SCOPED_TRACE(std::string(encoding) + " " + std::to_string(bits));
            client->sendJson({{"type", "settings"}, {"encoding", encoding}, {"interactive", false}});
            const json patch = {{"image", {{"width", 40}, {"height", 32}, {"bits", bits}}},
                                {"rotation", {{"y_deg", 5.0 * seq}}}};
            client->sendJson({{"type", "view"}, {"seq", seq}, {"view", patch}});
            auto pair = waitFinal(*client, seq);
            ASSERT_TRUE(pair);
            EXPECT_EQ(proto::encodingName(pair->header.encoding), encoding);
            const auto want = expected.render(viewFrom(patch));
            if (std::string(encoding) == "jpeg") {
                EXPECT_EQ(pair->header.bits, 8);
                EXPECT_EQ(pair->header.quality, 85);
                // Lossy: close on average, not equal.
                double error = 0;
                for (std::size_t i = 0; i < want.left.pixels.size(); ++i) {
                    const double w = bits == 16 ? want.left.pixels[i] / 257.0 : want.left.pixels[i];
                    error += std::abs(w - pair->images.left.pixels[i]);
                }
                EXPECT_LT(error / static_cast<double>(want.left.pixels.size()), 6.0);
            } else {
                EXPECT_EQ(pair->images.left.pixels, want.left.pixels);
                EXPECT_EQ(pair->images.right.pixels, want.right.pixels);
            }
            ++seq;
        }
    }
}

TEST(StreamServer, InteractiveThenFinal) {
    // Long enough that the worker picks the command's render within it on a slow machine (under TSan at
    // load 10, 100 ms was not: the first pair for seq 1 was already final).
    ServerProcess server(withArgs({"--idle-final-ms", "1000"}));
    ASSERT_GT(server.port(), 0);
    auto client = TestClient::connect(server.port());
    ASSERT_TRUE(client);
    client->sendJson({{"type", "settings"},
                      {"interactive", true},
                      {"interactive_scale", 2},
                      {"interactive_encoding", "jpeg"},
                      {"encoding", "zstd_delta"}});
    ASSERT_TRUE(client->nextJson());  // hello
    client->sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}, {"view", SMALL_VIEW}});
    ASSERT_TRUE(waitFinal(*client, 0));
    // The command comes when the render thread is idle, so its first pair is interactive.
    client->sendJson({{"type", "view"}, {"seq", 1}, {"view", {{"image", {{"width", 64}, {"height", 48}}}}}});
    bool sawInteractive = false;
    for (int i = 0; i < 10; ++i) {
        auto m = client->nextPair(30s);
        ASSERT_TRUE(m);
        auto pair = decodePair(*m);
        ASSERT_TRUE(pair);
        if (pair->header.seq != 1) {
            continue;  // the open's pair
        }
        if (!pair->header.isFinal()) {
            sawInteractive = true;
            EXPECT_EQ(pair->header.width, 32u);
            EXPECT_EQ(pair->header.encoding, proto::Encoding::Jpeg);
            continue;
        }
        EXPECT_EQ(pair->header.width, 64u);
        EXPECT_EQ(pair->header.height, 48u);
        EXPECT_EQ(pair->header.encoding, proto::Encoding::ZstdDelta);
        break;
    }
    EXPECT_TRUE(sawInteractive);
}

TEST(StreamServer, BurstOfCommandsIsCoalescedAndTheLastWins) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    auto client = openRawFinalSession(server.port());
    ASSERT_TRUE(client);
    constexpr int COMMANDS = 100;
    json patch;
    for (int seq = 1; seq <= COMMANDS; ++seq) {
        patch = {{"image", {{"width", 96}, {"height", 96}}},
                 {"window", {{"level", -600 + 5 * seq}}},
                 {"slab", {{"thickness_mm", 20}}}};
        client->sendJson({{"type", "view"}, {"seq", seq}, {"view", patch}});
    }
    int pairs = 0;
    auto last = waitFinal(*client, COMMANDS, &pairs);
    ASSERT_TRUE(last);
    EXPECT_LT(pairs, COMMANDS);
    ExpectedRenders expected;
    proto::View want = viewFrom(SMALL_VIEW);
    ASSERT_TRUE(proto::applyViewPatch(want, patch).hasValue());
    EXPECT_EQ(last->images.left.pixels, expected.render(want).left.pixels);
    client->sendJson({{"type", "stats"}});
    auto stats = client->nextJson();
    ASSERT_TRUE(stats);
    EXPECT_EQ(stats->at("views"), COMMANDS);
    EXPECT_GT(stats->at("pairs_coalesced").get<int>(), 0);
    EXPECT_GT(metric(server.port(), "slabcast_pairs_coalesced_total"), 0u);
}

// Views are latest-wins and never rate-limited (issue 11, defect 1): a 1,000-view burst and a
// closed-loop client that sends its next view the moment a pair arrives both get the pair of their
// last seq, with the token bucket set far below their rate; other messages are still limited.
TEST(StreamServer, ViewsOverTheRateAreMergedAndTheLastAlwaysComes) {
    ServerProcess server(withArgs({"--max-commands-per-s", "5", "--command-burst", "3"}));
    ASSERT_GT(server.port(), 0);
    auto client = openRawFinalSession(server.port());
    ASSERT_TRUE(client);
    constexpr int BURST = 1000;
    json patch;
    for (int seq = 1; seq <= BURST; ++seq) {
        patch = {{"image", {{"width", 48}, {"height", 40}}}, {"window", {{"level", -600 + seq}}}};
        client->sendJson({{"type", "view"}, {"seq", seq}, {"view", patch}});
    }
    std::vector<std::string> texts;
    auto last = waitFinal(*client, BURST, nullptr, &texts, 60s);
    ASSERT_TRUE(last) << "no final pair for seq " << BURST;
    for (const std::string& t : texts) {
        EXPECT_EQ(t.find("rate_limited"), std::string::npos) << t;
    }
    ExpectedRenders expected;
    proto::View want = viewFrom(SMALL_VIEW);
    ASSERT_TRUE(proto::applyViewPatch(want, patch).hasValue());
    EXPECT_EQ(last->images.left.pixels, expected.render(want).left.pixels);

    // Closed loop: the next view as soon as any pair answers the last one (bounded in count and time).
    // Final pairs only (settings above), so the pair that answers a seq is its final pair.
    uint32_t seq = BURST;
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    for (int i = 0; i < 300 && std::chrono::steady_clock::now() < deadline; ++i) {
        ++seq;
        client->sendJson({{"type", "view"}, {"seq", seq}, {"view", {{"window", {{"width", 800 + i}}}}}});
        ASSERT_TRUE(waitFinal(*client, seq, nullptr, &texts, 10s)) << "no pair answered seq " << seq;
    }
    EXPECT_GT(seq, static_cast<uint32_t>(BURST) + 50) << "the closed loop ran too slowly to test anything";
    for (const std::string& t : texts) {
        EXPECT_EQ(t.find("rate_limited"), std::string::npos) << t;
    }
    // The limit still holds for what it is for.
    for (int i = 0; i < 8; ++i) {
        client->sendJson({{"type", "ping"}, {"id", i}});
    }
    int limited = 0;
    for (int i = 0; i < 8; ++i) {
        auto reply = client->nextJson(10s);
        ASSERT_TRUE(reply);
        limited += reply->value("code", "") == "rate_limited";
    }
    EXPECT_GE(limited, 1);
}

// 300 handshakes at once against the default limit of 32 sessions, while a session streams: the
// server stays up, keeps serving that session, accepts up to its limit and answers every other
// handshake with 503 and the reason; when the storm's sockets close, their sessions are freed.
TEST(StreamServer, ThreeHundredHandshakesAtOnce) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    auto streaming = openRawFinalSession(server.port());
    ASSERT_TRUE(streaming);
    constexpr int STORM = 300;
    int accepted = 0, full = 0;
    {
        HandshakeStorm storm(server.port(), STORM);
        for (const auto& answer : storm.answers(120s)) {
            if (answer.status == 101) {
                ++accepted;
            } else {
                EXPECT_EQ(answer.status, 503) << answer.reason;
                EXPECT_NE(answer.reason.find("the server is full: all 32 sessions"), std::string::npos)
                    << answer.reason;
                full += answer.status == 503;
            }
        }
        EXPECT_EQ(accepted, 31) << "32 sessions, one of them the streaming one";
        EXPECT_EQ(full, STORM - accepted);
        // The storm's sessions are still open: the streaming session is served all the same.
        const json patch = {{"image", {{"width", 48}, {"height", 40}}}, {"window", {{"level", 123}}}};
        streaming->sendJson({{"type", "view"}, {"seq", 1}, {"view", patch}});
        auto pair = waitFinal(*streaming, 1);
        ASSERT_TRUE(pair) << "the streaming session got no pair during the storm";
        ExpectedRenders expected;
        proto::View want = viewFrom(SMALL_VIEW);
        ASSERT_TRUE(proto::applyViewPatch(want, patch).hasValue());
        EXPECT_EQ(pair->images.left.pixels, expected.render(want).left.pixels);
        EXPECT_EQ(metric(server.port(), "slabcast_refused_full_total"), static_cast<uint64_t>(full));
    }
    // The storm's sockets are closed: their sessions go, and a new client is let in.
    std::unique_ptr<TestClient> after;
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (!after && std::chrono::steady_clock::now() < deadline) {
        after = TestClient::connect(server.port());
    }
    ASSERT_TRUE(after) << "no session after the storm's sockets closed";
    EXPECT_EQ(after->nextJson()->at("type"), "hello");
}

TEST(StreamServer, SameStateIsRenderedOnceForTwoClients) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    auto a = TestClient::connect(server.port());
    auto b = TestClient::connect(server.port());
    ASSERT_TRUE(a && b);
    for (auto* c : {a.get(), b.get()}) {
        ASSERT_TRUE(c->nextJson());  // hello
        c->sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}, {"view", SMALL_VIEW}});
        ASSERT_TRUE(waitFinal(*c, 0));
    }
    EXPECT_EQ(metric(server.port(), "slabcast_renders_total"), 1u);
    EXPECT_EQ(metric(server.port(), "slabcast_render_shares_total"), 1u);
}

TEST(StreamServer, SlowReaderGetsTheNewestPairAndOthersKeepTheirFrames) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    auto slow = TestClient::connect(server.port());
    auto other = TestClient::connect(server.port());
    ASSERT_TRUE(slow && other);
    slow->sendJson({{"type", "settings"}, {"encoding", "raw"}, {"interactive", false}});
    openVolume(*slow);
    openVolume(*other);
    slow->setReading(false);
    constexpr int COMMANDS = 100;
    for (int seq = 1; seq <= COMMANDS; ++seq) {
        // 256 x 256 x 16 bits raw: 256 KiB a pair, so a stalled socket fills after a few.
        slow->sendJson({{"type", "view"},
                        {"seq", seq},
                        {"view",
                         {{"image", {{"width", 256}, {"height", 256}, {"bits", 16}}},
                          {"window", {{"level", -600 + seq}}},
                          {"slab", {{"samples_per_slice", 0.5}}}}}});
    }
    // While the slow one reads nothing, the other session keeps getting its pairs.
    for (uint32_t seq = 1; seq <= 3; ++seq) {
        other->sendJson({{"type", "view"},
                         {"seq", seq},
                         {"view", {{"image", {{"width", 32}, {"height", 32}}}, {"zoom", 1.0 + seq}}}});
        ASSERT_TRUE(waitFinal(*other, seq)) << "seq " << seq;
    }
    slow->setReading(true);
    int pairs = 0;
    auto last = waitFinal(*slow, COMMANDS, &pairs);
    ASSERT_TRUE(last);
    EXPECT_LT(pairs, COMMANDS / 2) << "a slow reader must not get a backlog of stale pairs";
}

struct BadCase {
    const char* name;
    std::string text;
    const char* code;
    std::optional<uint32_t> seq;
};

TEST(StreamServer, EveryKindOfBadMessageGetsAnErrorAndTheSessionStaysOpen) {
    ServerProcess server(withArgs({"--max-message-bytes", "4096", "--max-image-pixels", "100000"}));
    ASSERT_GT(server.port(), 0);
    auto client = TestClient::connect(server.port());
    ASSERT_TRUE(client);
    ASSERT_TRUE(client->nextJson());  // hello
    client->sendJson({{"type", "view"}, {"seq", 1}, {"view", SMALL_VIEW}});
    auto early = client->nextJson();
    ASSERT_TRUE(early);
    EXPECT_EQ(early->value("code", ""), "bad_message") << early->dump();  // view before open

    const std::vector<BadCase> cases = {
        {"invalid JSON", "{\"type\": \"view\",", "bad_json", std::nullopt},
        {"invalid UTF-8", "{\"type\": \"ping\", \"x\": \"\xff\xfe\"}", "bad_json", std::nullopt},
        {"not an object", "[1, 2, 3]", "bad_message", std::nullopt},
        {"no type", R"({"seq": 4})", "bad_message", 4},
        {"type not a string", R"({"type": 7})", "bad_message", std::nullopt},
        {"unknown type", R"({"type": "teleport", "seq": 5})", "unknown_type", 5},
        {"seq of the wrong type", R"({"type": "view", "seq": "six"})", "bad_field", std::nullopt},
        {"negative seq", R"({"type": "view", "seq": -1})", "out_of_range", std::nullopt},
        {"missing seq", R"({"type": "view", "view": {}})", "bad_message", std::nullopt},
        {"view not an object", R"({"type": "view", "seq": 8, "view": 3})", "bad_field", 8},
        {"field of the wrong type", R"({"type": "view", "seq": 9, "view": {"zoom": "big"}})", "bad_field", 9},
        {"out of range", R"({"type": "view", "seq": 10, "view": {"zoom": 0}})", "out_of_range", 10},
        {"bad enum", R"({"type": "view", "seq": 11, "view": {"mode": "xray"}})", "out_of_range", 11},
        {"bad bits", R"({"type": "view", "seq": 12, "view": {"image": {"bits": 12}}})", "out_of_range", 12},
        {"image over the limit",
         R"({"type": "view", "seq": 13, "view": {"image": {"width": 4096, "height": 4096}}})", "too_large",
         13},
        {"unknown preset", R"({"type": "view", "seq": 14, "preset": "x-ray"})", "out_of_range", 14},
        {"unknown volume", R"({"type": "open", "volume": "/etc/passwd"})", "unknown_volume", std::nullopt},
        {"volume not a string", R"({"type": "open", "volume": 3})", "bad_field", std::nullopt},
        {"bad encoding", R"({"type": "settings", "encoding": "gif", "seq": 15})", "out_of_range", 15},
        {"bad jpeg quality", R"({"type": "settings", "jpeg_quality": 101})", "out_of_range", std::nullopt},
        {"nested too deep",
         "{\"type\": \"view\", \"seq\": 16, \"view\": {\"zoom\": " + std::string(40, '[') +
             std::string(40, ']') + "}}",
         "bad_message", std::nullopt},
        {"huge message", "{\"type\": \"ping\", \"pad\": \"" + std::string(100000, 'x') + "\"}", "too_large",
         std::nullopt},
    };
    client->sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}, {"view", SMALL_VIEW}});
    auto opened = client->nextJson();
    ASSERT_TRUE(opened);
    ASSERT_EQ(opened->at("type"), "opened");
    for (const auto& c : cases) {
        SCOPED_TRACE(c.name);
        client->sendText(c.text);
        auto reply = client->nextJson();
        ASSERT_TRUE(reply);
        EXPECT_EQ(reply->value("type", ""), "error") << reply->dump();
        EXPECT_EQ(reply->value("code", ""), c.code) << reply->dump();
        EXPECT_FALSE(reply->value("message", "").empty());
        if (c.seq) {
            EXPECT_EQ(reply->value("seq", -1), static_cast<int64_t>(*c.seq));
        }
    }
    {
        SCOPED_TRACE("binary message");
        client->sendBinary({'S', 'L', 'B', 'C', 0, 1});
        auto reply = client->nextJson();
        ASSERT_TRUE(reply);
        EXPECT_EQ(reply->value("code", ""), "bad_message");
    }
    // The out-of-range messages changed nothing, and the session still works.
    client->sendJson({{"type", "ping"}, {"id", 42}});
    auto pong = client->nextJson();
    ASSERT_TRUE(pong);
    EXPECT_EQ(pong->at("type"), "pong");
    EXPECT_EQ(pong->at("id"), 42);
    client->sendJson({{"type", "view"}, {"seq", 99}, {"view", {{"zoom", 2}}}});
    ASSERT_TRUE(waitFinal(*client, 99));
    EXPECT_FALSE(client->closed());
    // Another session was never disturbed.
    auto other = connectAndOpen(server.port());
    ASSERT_TRUE(other);
    ASSERT_TRUE(other->nextPair());
    // /metrics counts each of those errors under its code.
    std::map<std::string, int> expected = {{"bad_message", 2}};  // view before open, binary
    for (const auto& c : cases) {
        expected[c.code]++;
    }
    const std::string metrics = httpGet(server.port(), "/metrics").body;
    for (const auto& [code, count] : expected) {
        const std::string line =
            "slabcast_errors_total{code=\"" + code + "\"} " + std::to_string(count) + "\n";
        EXPECT_NE(metrics.find(line), std::string::npos) << line << metrics;
    }
    EXPECT_NE(metrics.find("slabcast_errors_total{code=\"internal\"} 0\n"), std::string::npos);
}

TEST(StreamServer, TokenIsRequiredWhenConfigured) {
    ServerProcess server(withArgs({"--token", "s3cret"}));
    ASSERT_GT(server.port(), 0);
    std::string error;
    EXPECT_FALSE(TestClient::connect(server.port(), {}, &error));
    TestClient::Options wrong;
    wrong.path = "/stream?token=guess";
    EXPECT_FALSE(TestClient::connect(server.port(), wrong, &error));
    TestClient::Options query;
    query.path = "/stream?token=s3cret";
    auto a = TestClient::connect(server.port(), query, &error);
    ASSERT_TRUE(a) << error;
    EXPECT_EQ(a->nextJson()->at("type"), "hello");
    TestClient::Options subprotocol;
    subprotocol.subprotocols = "slabcast, slabcast.token.s3cret";
    auto b = TestClient::connect(server.port(), subprotocol, &error);
    ASSERT_TRUE(b) << error;
    EXPECT_EQ(b->nextJson()->at("type"), "hello");
    EXPECT_EQ(httpGet(server.port(), "/metrics").status, 401)
        << "a server with a token shows /metrics to bearers";
    EXPECT_GE(metric(server.port(), "slabcast_refused_connections_total", "s3cret"), 2u);
}

TEST(StreamServer, WrongPathSubprotocolAndOriginAreRefused) {
    ServerProcess server(withArgs({"--allow-origin", "http://viewer.example"}));
    ASSERT_GT(server.port(), 0);
    TestClient::Options path;
    path.path = "/elsewhere";
    EXPECT_FALSE(TestClient::connect(server.port(), path));
    TestClient::Options origin;
    origin.origin = "evil.example";  // lws's client writes Origin: http://<this>
    EXPECT_FALSE(TestClient::connect(server.port(), origin));
    TestClient::Options good;
    good.origin = "viewer.example";
    EXPECT_TRUE(TestClient::connect(server.port(), good));
}

TEST(StreamServer, SessionAndRateLimits) {
    ServerProcess server(
        withArgs({"--max-sessions", "2", "--max-commands-per-s", "1", "--command-burst", "3"}));
    ASSERT_GT(server.port(), 0);
    auto a = TestClient::connect(server.port());
    auto b = TestClient::connect(server.port());
    ASSERT_TRUE(a && b);
    ASSERT_TRUE(a->nextJson());
    std::string error;
    EXPECT_FALSE(TestClient::connect(server.port(), {}, &error));
    // A full server answers the handshake with 503 and a reason (a router can try another backend),
    // and counts it.
    const HttpReply full = httpRequest(server.port(), websocketUpgradeRequest(), 5s);
    EXPECT_EQ(full.status, 503);
    EXPECT_NE(full.body.find("the server is full: all 2 sessions"), std::string::npos) << full.body;
    EXPECT_EQ(metric(server.port(), "slabcast_refused_full_total"), 2u);
    for (int i = 0; i < 6; ++i) {
        a->sendJson({{"type", "ping"}, {"id", i}});
    }
    int pongs = 0;
    int limited = 0;
    for (int i = 0; i < 6; ++i) {
        auto reply = a->nextJson();
        ASSERT_TRUE(reply);
        pongs += reply->at("type") == "pong";
        limited += reply->value("code", "") == "rate_limited";
    }
    EXPECT_GE(pongs, 3);
    EXPECT_GE(limited, 1);
    b.reset();  // a slot frees up
    std::unique_ptr<TestClient> c;
    for (int attempt = 0; attempt < 50 && !c; ++attempt) {
        c = TestClient::connect(server.port());  // the close may take a moment to reach the server
    }
    EXPECT_TRUE(c);
}

TEST(StreamServer, HttpEndpoints) {
    const auto root = std::filesystem::temp_directory_path() / ("slabcast-web-" + std::to_string(getpid()));
    std::filesystem::create_directories(root / "sub");
    std::ofstream(root / "index.html") << "<p>client</p>";
    std::ofstream(root / "sub" / "app.js") << "export const x = 1;";
    std::ofstream(root / ".secret") << "hidden";
    {
        ServerProcess server(withArgs({"--web-root", root.string()}));
        ASSERT_GT(server.port(), 0);
        EXPECT_EQ(httpGet(server.port(), "/healthz").body, "ok\n");
        const auto metrics = httpGet(server.port(), "/metrics");
        EXPECT_EQ(metrics.status, 200);
        for (const char* name :
             {"slabcast_sessions", "slabcast_pairs_sent_total", "slabcast_pairs_coalesced_total",
              "slabcast_render_seconds_bucket", "slabcast_encode_seconds_count", "slabcast_bytes_sent_total",
              "slabcast_errors_total{code=\"bad_json\"}", "process_cpu_seconds_total",
              "process_resident_memory_bytes", "process_start_time_seconds", "slabcast_renderer_info{"}) {
            EXPECT_NE(metrics.body.find(name), std::string::npos) << name;
        }
        EXPECT_EQ(httpGet(server.port(), "/").body, "<p>client</p>");
        EXPECT_EQ(httpGet(server.port(), "/sub/app.js").body, "export const x = 1;");
        for (const char* bad : {"/../../etc/passwd", "/sub/../../etc/passwd", "/.secret",
                                "/%2e%2e/etc/passwd", "/sub/missing.js", "/etc/passwd"}) {
            const auto r = httpGet(server.port(), bad);
            EXPECT_NE(r.status, 200) << bad;
            EXPECT_EQ(r.body.find("root:"), std::string::npos) << bad;
            EXPECT_EQ(r.body.find("hidden"), std::string::npos) << bad;
        }
    }
    std::filesystem::remove_all(root);
    ServerProcess placeholder(BASE_ARGS);
    ASSERT_GT(placeholder.port(), 0);
    EXPECT_NE(httpGet(placeholder.port(), "/").body.find("slabcast"), std::string::npos);
}

TEST(StreamServer, ServesWssWithACertificateAndKey) {
    const auto dir = std::filesystem::temp_directory_path() / ("slabcast-tls-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    const auto cert = (dir / "cert.pem").string();
    const auto key = (dir / "key.pem").string();
    const auto made = runProgram({"/usr/bin/openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes",
                                  "-keyout", key, "-out", cert, "-days", "2", "-subj", "/CN=127.0.0.1"},
                                 60s);
    if (made.status != 0) {
        std::filesystem::remove_all(dir);
        GTEST_SKIP() << "openssl could not make a test certificate";
    }
    {
        ServerProcess server(withArgs({"--tls-cert", cert, "--tls-key", key}));
        ASSERT_GT(server.port(), 0);
        EXPECT_NE(server.readyLine().find("wss://"), std::string::npos) << server.readyLine();
        TestClient::Options tls;
        tls.tls = true;
        std::string error;
        auto client = TestClient::connect(server.port(), tls, &error);
        ASSERT_TRUE(client) << error;
        openVolume(*client);
        ASSERT_TRUE(client->nextPair());
        EXPECT_FALSE(TestClient::connect(server.port(), {}, &error, 10s));  // plain ws is refused
    }
    std::filesystem::remove_all(dir);
}

TEST(StreamServer, StopsGracefullyOnSigterm) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    auto client = connectAndOpen(server.port());
    ASSERT_TRUE(client);
    EXPECT_EQ(server.stop(), 0);
}

TEST(StreamServer, BadCommandLineExitsWithTwo) {
    EXPECT_EQ(runProgram({ServerProcess::serverPath(), "--max-sessions", "0"}, 20s).status, 2);
    EXPECT_EQ(runProgram({ServerProcess::serverPath(), "--bind", "0.0.0.0", "--port", "0"}, 20s).status, 2);
    EXPECT_EQ(
        runProgram({ServerProcess::serverPath(), "--volume", "/nonexistent.nii", "--port", "0"}, 60s).status,
        1);
}

}  // namespace
}  // namespace slabcast::testing
