// SessionProtocol without a socket: admission, each message's dispatch, the rate limit (costly
// commands limited, views merged and never dropped), the reply bound, and what hello and stats say.
// The render side is a recorder of what the protocol submits; the clock is the test's.

#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "net/SessionProtocol.hpp"
#include "session/Catalog.hpp"
#include "session/ServerMetrics.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::net {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using Clock = SessionProtocol::Clock;

struct Submitted {
    uint64_t session = 0;
    session::SessionRequest request;
    bool isCommand = false;
};

class SessionProtocolTest : public ::testing::Test {
  protected:
    void SetUp() override { makeProtocol(); }

    void makeProtocol() {
        auto listed =
            session::Catalog::list({"phantom:64x64x16", "phantom:32x32x8"}, "", [](const std::string&) {});
        ASSERT_TRUE(listed.hasValue());
        mCatalog = listed.value();
        SessionProtocol::RenderHooks hooks{
            [this](uint64_t id, const session::SessionRequest& r, bool isCommand) {
                mSubmitted.push_back({id, r, isCommand});
            },
            [] {
                return json::array({{{"id", "phantom-64x64x16"}}, {{"id", "phantom-32x32x8"}}});
            },
            [this](uint64_t id) { mKeyframes.push_back(id); }};
        mProtocol.emplace(mConfig, mCatalog, mMetrics, "fake", hooks);
    }

    // A started session whose hello has been read.
    SessionState startSession(std::string urlVolume = "") {
        SessionState s;
        mProtocol->start(s, 7, std::move(urlVolume), mNow);
        EXPECT_EQ(s.textOut.size(), 1u);
        s.textOut.clear();
        return s;
    }

    void send(SessionState& s, const json& message) {
        mProtocol->receive(s, {message.dump(), false, false, message.dump().size()}, mNow);
    }

    // Pops every queued reply, parsed.
    static std::vector<json> replies(SessionState& s) {
        std::vector<json> out;
        for (const std::string& t : s.textOut) {
            out.push_back(json::parse(t));
        }
        s.textOut.clear();
        return out;
    }
    static json onlyReply(SessionState& s) {
        auto r = replies(s);
        EXPECT_EQ(r.size(), 1u);
        return r.empty() ? json() : r.front();
    }

    // What the server answers a handshake: "status reason" when it refuses it, else "admitted".
    std::string answer(const SessionProtocol::Handshake& h, int openSessions = 0,
                       const std::string& notReady = "") {
        const auto r = mProtocol->admit(h, openSessions, notReady);
        return r ? std::to_string(r->httpStatus) + " " + r->reason : "admitted";
    }

    SessionProtocol::Handshake goodHandshake() const {
        SessionProtocol::Handshake h;
        h.subprotocol = "slabcast";
        h.path = "/stream";
        return h;
    }

    ServerConfig mConfig;
    session::Catalog mCatalog;
    session::ServerMetrics mMetrics;
    std::vector<Submitted> mSubmitted;
    std::vector<uint64_t> mKeyframes;
    std::optional<SessionProtocol> mProtocol;
    Clock::time_point mNow = Clock::time_point{} + 1000s;
};

TEST_F(SessionProtocolTest, AdmitsAPlainHandshakeAndRefusesWrongSubprotocolOrPath) {
    EXPECT_FALSE(mProtocol->admit(goodHandshake(), 0, ""));
    auto h = goodHandshake();
    h.subprotocol = "";
    EXPECT_EQ(answer(h), "400 subprotocol slabcast not requested");
    h = goodHandshake();
    h.path = "/other";
    const std::string other = answer(h);
    EXPECT_EQ(other.substr(0, 4), "404 ") << other;
    EXPECT_EQ(mMetrics.refusedConnections.load(), 2u);
    EXPECT_EQ(mMetrics.refusedFull.load(), 0u);
}

TEST_F(SessionProtocolTest, OriginMustBeListedWhenOriginsAreConfigured) {
    mConfig.allowedOrigins = {"https://viewer.example"};
    makeProtocol();
    auto h = goodHandshake();
    EXPECT_FALSE(mProtocol->admit(h, 0, "")) << "a client that sends no Origin is not a browser";
    h.origin = "https://viewer.example";
    EXPECT_FALSE(mProtocol->admit(h, 0, ""));
    h.origin = "https://evil.example";
    EXPECT_EQ(answer(h), "403 origin not allowed");
}

TEST_F(SessionProtocolTest, TokenComesAsQueryArgumentOrSubprotocolAndIsChecked) {
    mConfig.tokens = access::TokenTable::single("s3cret");
    makeProtocol();
    auto h = goodHandshake();
    EXPECT_EQ(answer(h), "401 no token");
    h.tokenArgument = "s3cre";
    EXPECT_EQ(answer(h), "401 wrong token");
    h.tokenArgument = "s3cret";
    EXPECT_EQ(answer(h), "admitted");
    h.tokenArgument = "";
    h.protocolHeader = "slabcast,  slabcast.token.s3cret ";
    EXPECT_EQ(answer(h), "admitted");
    h.protocolHeader = "slabcast, slabcast.token.s3cretX";
    EXPECT_EQ(answer(h), "401 wrong token");
}

TEST_F(SessionProtocolTest, NotReadyUnknownUrlVolumeAndAFullServerAreRefusedWithReasons) {
    auto r = mProtocol->admit(goodHandshake(), 0, "loading phantom");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->httpStatus, 503);
    EXPECT_EQ(r->reason, "not ready: loading phantom");
    EXPECT_FALSE(r->full);

    auto h = goodHandshake();
    h.volumeArgument = "phantom-32x32x8";
    EXPECT_EQ(answer(h), "admitted");
    h.volumeArgument = "lung-7";
    EXPECT_EQ(answer(h), "404 volume lung-7 is not held by this server");
    h.volumeArgument = "<script>";
    EXPECT_EQ(answer(h).find("<script>"), std::string::npos) << "only a catalogue-like id is echoed";

    EXPECT_FALSE(mProtocol->admit(goodHandshake(), mConfig.maxSessions - 1, ""));
    r = mProtocol->admit(goodHandshake(), mConfig.maxSessions, "");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->httpStatus, 503);
    EXPECT_TRUE(r->full);
    EXPECT_EQ(r->reason,
              "the server is full: all 32 sessions (max_sessions) are in use; try again later or "
              "another server");
    EXPECT_EQ(mMetrics.refusedConnections.load(), 4u);
    EXPECT_EQ(mMetrics.refusedFull.load(), 1u);
}

TEST_F(SessionProtocolTest, HelloDescribesTheServerFromItsConfiguration) {
    mConfig.maxSessions = 5;
    mConfig.maxCommandsPerS = 60;
    mConfig.serverVersion = "9.9.9";
    mConfig.qualityLadder = json::array({{{"setting", "s1p1"}}});
    makeProtocol();
    SessionState s;
    mProtocol->start(s, 42, "", mNow);
    EXPECT_EQ(s.id, 42u);
    EXPECT_EQ(s.request.view, proto::View::defaults());
    const json hello = onlyReply(s);
    EXPECT_EQ(hello.at("type"), "hello");
    EXPECT_EQ(hello.at("protocol"), "slabcast");
    EXPECT_EQ(hello.at("server_version"), "9.9.9");
    EXPECT_EQ(hello.at("backend"), "fake");
    EXPECT_EQ(hello.at("volumes").size(), 2u);
    EXPECT_EQ(hello.at("limits").at("max_sessions"), 5);
    EXPECT_EQ(hello.at("limits").at("max_commands_per_s"), 60.0);
    EXPECT_EQ(hello.at("limits").at("command_burst"), mConfig.commandBurst);
    EXPECT_EQ(hello.at("encodings").size(), static_cast<std::size_t>(proto::ENCODING_COUNT));
    EXPECT_GT(hello.at("presets").size(), 4u);
    EXPECT_EQ(hello.at("quality_ladder"), mConfig.qualityLadder);
    EXPECT_EQ(hello.at("defaults").at("idle_final_ms"), mConfig.idleFinalMs);
    EXPECT_EQ(hello.at("view"), proto::viewToJson(proto::View::defaults()));
}

TEST_F(SessionProtocolTest, OpenSubmitsAFinalRenderOfTheVolumeAndReplies) {
    SessionState s = startSession();
    send(s, {{"type", "open"},
             {"volume", "phantom-32x32x8"},
             {"seq", 3},
             {"view", {{"window", {{"level", 55}}}}}});
    const json opened = onlyReply(s);
    EXPECT_EQ(opened.at("type"), "opened");
    EXPECT_EQ(opened.at("volume"), "phantom-32x32x8");
    EXPECT_EQ(opened.at("view").at("window").at("level"), 55.0);
    ASSERT_EQ(mSubmitted.size(), 1u);
    EXPECT_EQ(mSubmitted[0].session, 7u);
    EXPECT_EQ(mSubmitted[0].request.volumeIndex, 1);
    EXPECT_EQ(mSubmitted[0].request.seq, 3u);
    EXPECT_EQ(mSubmitted[0].request.view.window.level, 55.0);
    EXPECT_FALSE(mSubmitted[0].isCommand) << "open wants its final pair at once";
    EXPECT_TRUE(s.opened);
    EXPECT_EQ(mProtocol->opensByVolume(), (std::vector<uint64_t>{0, 1}));
}

TEST_F(SessionProtocolTest, OpenOfAnUnknownVolumeOrAnotherThanTheUrlsIsAnError) {
    SessionState s = startSession();
    send(s, {{"type", "open"}, {"volume", "lung"}});
    json e = onlyReply(s);
    EXPECT_EQ(e.at("type"), "error");
    EXPECT_EQ(e.at("code"), "unknown_volume");
    EXPECT_NE(e.at("message").get<std::string>().find("(phantom-64x64x16, phantom-32x32x8), got \"lung\""),
              std::string::npos)
        << e.dump();

    SessionState routed = startSession("phantom-64x64x16");
    send(routed, {{"type", "open"}, {"volume", "phantom-32x32x8"}});
    e = onlyReply(routed);
    EXPECT_EQ(e.at("code"), "unknown_volume");
    EXPECT_NE(e.at("message").get<std::string>().find("the volume the URL named (phantom-64x64x16)"),
              std::string::npos);
    EXPECT_TRUE(mSubmitted.empty());
    EXPECT_FALSE(s.opened || routed.opened);
    EXPECT_EQ(mMetrics.errors[static_cast<std::size_t>(proto::ErrorCode::UnknownVolume)].load(), 2u);
}

TEST_F(SessionProtocolTest, ViewBeforeOpenIsAnErrorAndAfterOpenIsACommandWithItsSeq) {
    SessionState s = startSession();
    send(s, {{"type", "view"}, {"seq", 1}, {"view", {{"zoom", 2}}}});
    json e = onlyReply(s);
    EXPECT_EQ(e.at("code"), "bad_message");
    EXPECT_EQ(e.at("seq"), 1);
    EXPECT_TRUE(mSubmitted.empty());

    send(s, {{"type", "open"}, {"volume", "phantom-64x64x16"}});
    replies(s);
    send(s, {{"type", "view"}, {"seq", 2}, {"view", {{"window", {{"level", -600}}}}}});
    EXPECT_TRUE(s.textOut.empty()) << "a view is answered by a pair, not a text";
    ASSERT_EQ(mSubmitted.size(), 2u);
    EXPECT_TRUE(mSubmitted[1].isCommand);
    EXPECT_EQ(mSubmitted[1].request.seq, 2u);
    EXPECT_EQ(mSubmitted[1].request.view.window.level, -600.0);

    // A bad view changes nothing (all or nothing) and names the field.
    send(s, {{"type", "view"}, {"seq", 3}, {"view", {{"window", {{"level", 10}}}, {"zoom", 0}}}});
    e = onlyReply(s);
    EXPECT_EQ(e.at("code"), "out_of_range");
    EXPECT_EQ(e.at("seq"), 3);
    EXPECT_EQ(s.request.view.window.level, -600.0);
    EXPECT_EQ(s.request.seq, 2u);
    EXPECT_EQ(mSubmitted.size(), 2u);
}

TEST_F(SessionProtocolTest, AnImageOverThePixelLimitIsTooLarge) {
    mConfig.maxImagePixels = 10000;
    makeProtocol();
    SessionState s = startSession();
    send(s, {{"type", "open"},
             {"volume", "phantom-64x64x16"},
             {"view", {{"image", {{"width", 200}, {"height", 100}}}}}});
    const json e = onlyReply(s);
    EXPECT_EQ(e.at("code"), "too_large");
    EXPECT_NE(e.at("message").get<std::string>().find("at most 10000 pixels, got 200x100"),
              std::string::npos);
    EXPECT_FALSE(s.opened);
}

TEST_F(SessionProtocolTest, SettingsAreRepliedAndRenderOnlyOnceOpened) {
    SessionState s = startSession();
    send(s, {{"type", "settings"}, {"encoding", "raw"}, {"jpeg_quality", 40}});
    json reply = onlyReply(s);
    EXPECT_EQ(reply.at("type"), "settings");
    EXPECT_EQ(reply.at("jpeg_quality"), 40);
    EXPECT_EQ(s.request.settings.jpegQuality, 40);
    EXPECT_TRUE(mSubmitted.empty());
    send(s, {{"type", "open"}, {"volume", "phantom-64x64x16"}});
    replies(s);
    send(s, {{"type", "settings"}, {"interactive", false}});
    reply = onlyReply(s);
    EXPECT_EQ(reply.at("interactive"), false);
    ASSERT_EQ(mSubmitted.size(), 2u);
    EXPECT_FALSE(mSubmitted[1].isCommand);
    EXPECT_FALSE(mSubmitted[1].request.settings.interactive);
    EXPECT_EQ(mSubmitted[1].request.settings.jpegQuality, 40);
}

TEST_F(SessionProtocolTest, PingIsAnsweredWithItsId) {
    SessionState s = startSession();
    send(s, {{"type", "ping"}, {"id", 77}});
    const json pong = onlyReply(s);
    EXPECT_EQ(pong.at("type"), "pong");
    EXPECT_EQ(pong.at("id"), 77);
    EXPECT_TRUE(pong.at("server_time_ms").is_number_integer());
}

// A keyframe request reaches the render side and is not answered; a flood of them meets the bucket.
TEST_F(SessionProtocolTest, KeyframeRequestsGoToTheRenderSideUnansweredAndAreRateLimited) {
    mConfig.maxCommandsPerS = 5;
    mConfig.commandBurst = 3;
    makeProtocol();
    SessionState s = startSession();
    for (int i = 0; i < 10; ++i) {
        send(s, {{"type", "keyframe"}});
    }
    EXPECT_EQ(mKeyframes, std::vector<uint64_t>(3, 7));  // the burst; the clock stands still
    for (const json& reply : replies(s)) {
        EXPECT_EQ(reply.at("code"), "rate_limited") << reply.dump();
    }
}

TEST_F(SessionProtocolTest, BinaryOversizedAndUnparsableMessagesAreErrorsAndTheSessionGoesOn) {
    SessionState s = startSession();
    mProtocol->receive(s, {"", true, false, 12}, mNow);
    json e = onlyReply(s);
    EXPECT_EQ(e.at("code"), "bad_message");
    EXPECT_NE(e.at("message").get<std::string>().find("got 12 binary bytes"), std::string::npos);
    mProtocol->receive(s, {"", false, true, 70000}, mNow);
    e = onlyReply(s);
    EXPECT_EQ(e.at("code"), "too_large");
    EXPECT_NE(e.at("message").get<std::string>().find("at most 65536 bytes, got 70000"), std::string::npos);
    mProtocol->receive(s, {"{\"type\": ", false, false, 9}, mNow);
    EXPECT_EQ(onlyReply(s).at("code"), "bad_json");
    send(s, {{"type", "teleport"}, {"seq", 5}});
    e = onlyReply(s);
    EXPECT_EQ(e.at("code"), "unknown_type");
    EXPECT_EQ(e.at("seq"), 5);
    send(s, {{"type", "ping"}});
    EXPECT_EQ(onlyReply(s).at("type"), "pong");
    EXPECT_EQ(s.stats.commands, 5u);
    EXPECT_EQ(s.stats.errors, 4u);
    EXPECT_EQ(mMetrics.commands.load(), 5u);
}

// The defect 1: a view over the rate is merged, never dropped; the limit is for what costs.
TEST_F(SessionProtocolTest, ABurstOfViewsIsNeverLimitedAndTheLastIsSubmitted) {
    mConfig.maxCommandsPerS = 5;
    mConfig.commandBurst = 3;
    makeProtocol();
    SessionState s = startSession();
    send(s, {{"type", "open"}, {"volume", "phantom-64x64x16"}});
    replies(s);
    constexpr int BURST = 1000;
    for (int seq = 1; seq <= BURST; ++seq) {
        send(s, {{"type", "view"}, {"seq", seq}, {"view", {{"window", {{"level", -600 + seq}}}}}});
    }
    EXPECT_TRUE(s.textOut.empty()) << s.textOut.front();
    ASSERT_EQ(mSubmitted.size(), 1u + BURST);
    EXPECT_EQ(mSubmitted.back().request.seq, static_cast<uint32_t>(BURST));
    EXPECT_EQ(mSubmitted.back().request.view.window.level, -600.0 + BURST);
    EXPECT_EQ(mMetrics.errors[static_cast<std::size_t>(proto::ErrorCode::RateLimited)].load(), 0u);
}

TEST_F(SessionProtocolTest, CostlyCommandsAreLimitedWhileViewsInBetweenAreMerged) {
    mConfig.maxCommandsPerS = 10;
    mConfig.commandBurst = 4;
    makeProtocol();
    SessionState s = startSession();
    send(s, {{"type", "open"}, {"volume", "phantom-64x64x16"}});  // the first of the burst's 4
    replies(s);
    int pongs = 0;
    int limited = 0;
    for (int i = 0; i < 6; ++i) {
        send(s, {{"type", "ping"}, {"id", i}, {"seq", 100 + i}});
        send(s, {{"type", "view"}, {"seq", i + 1}, {"view", {{"zoom", 1 + i * 0.1}}}});
    }
    for (const json& r : replies(s)) {
        pongs += r.at("type") == "pong";
        if (r.value("code", "") == "rate_limited") {
            ++limited;
            EXPECT_EQ(r.at("message"),
                      "commands must come at most 10 a second (bursts of 4); this one was dropped");
            EXPECT_GE(r.at("seq").get<int>(), 103);
        }
    }
    EXPECT_EQ(pongs, 3);
    EXPECT_EQ(limited, 3);
    ASSERT_EQ(mSubmitted.size(), 7u) << "every view was merged and submitted";
    EXPECT_EQ(mSubmitted.back().request.seq, 6u);
    // Unparsable messages cost a token too (each is an error reply).
    mProtocol->receive(s, {"not json", false, false, 8}, mNow);
    EXPECT_EQ(onlyReply(s).at("code"), "rate_limited");
    // The bucket refills at the rate: 0.25 s is 2.5 tokens, so two more pings pass.
    mNow += 250ms;
    for (int i = 0; i < 3; ++i) {
        send(s, {{"type", "ping"}});
    }
    const auto after = replies(s);
    ASSERT_EQ(after.size(), 3u);
    EXPECT_EQ(after[0].at("type"), "pong");
    EXPECT_EQ(after[1].at("type"), "pong");
    EXPECT_EQ(after[2].at("code"), "rate_limited");
    // It never holds more than a burst.
    mNow += 3600s;
    for (int i = 0; i < 5; ++i) {
        send(s, {{"type", "ping"}});
    }
    EXPECT_EQ(replies(s).back().at("code"), "rate_limited");
}

TEST_F(SessionProtocolTest, RepliesBeyondTheBoundAreDroppedAndCounted) {
    SessionState s = startSession();
    for (int i = 0; i < 100; ++i) {
        send(s, {{"type", "teleport"}});
    }
    EXPECT_EQ(s.textOut.size(), SessionProtocol::MAX_QUEUED_TEXT);
    s.textOut.clear();
    send(s, {{"type", "stats"}});
    const json stats = onlyReply(s);
    EXPECT_EQ(stats.at("replies_dropped"), 100 - SessionProtocol::MAX_QUEUED_TEXT);
    EXPECT_EQ(stats.at("errors"), 100);
}

TEST_F(SessionProtocolTest, PairsGetTheSessionsFrameIdsAndTheirSeqAndAreCountedInStats) {
    mConfig.qualityLadder = json::array({{{"setting", "s1p1"}}, {{"setting", "s2p1"}}});
    makeProtocol();
    SessionState s = startSession();
    send(s, {{"type", "open"}, {"volume", "phantom-64x64x16"}});
    replies(s);
    for (int seq = 1; seq <= 4; ++seq) {
        send(s, {{"type", "view"}, {"seq", seq}, {"view", {{"zoom", 1 + seq * 0.1}}}});
    }
    auto encoded = std::make_shared<session::EncodedPair>();
    encoded->header.renderUs = 3000;
    encoded->header.encodeUs = 1000;
    encoded->header.setting = 1;
    // The delivery's error, not the cached encoding's: the step may have been measured since.
    encoded->header.errorCentiCounts = 999;
    const proto::FrameHeader interactive = mProtocol->frameHeaderFor(s, {encoded, 2, 250});
    EXPECT_EQ(interactive.errorCentiCounts, 250);
    EXPECT_EQ(interactive.frameId, 1u);
    EXPECT_EQ(interactive.seq, 2u);
    mProtocol->pairSent(s, interactive, 1000);
    auto finalPair = std::make_shared<session::EncodedPair>(*encoded);
    finalPair->header.flags = proto::FRAME_FINAL;
    finalPair->header.setting = 0;
    finalPair->header.errorCentiCounts = proto::FRAME_ERROR_UNMEASURED;
    const proto::FrameHeader last =
        mProtocol->frameHeaderFor(s, {finalPair, 4, proto::FRAME_ERROR_UNMEASURED});
    EXPECT_EQ(last.frameId, 2u);
    EXPECT_EQ(last.seq, 4u);
    mProtocol->pairSent(s, last, 3000);

    mNow += 2500ms;
    send(s, {{"type", "stats"}});
    const json stats = onlyReply(s);
    EXPECT_EQ(stats.at("commands"), 6);
    EXPECT_EQ(stats.at("views"), 4);
    EXPECT_EQ(stats.at("pairs_sent"), 2);
    EXPECT_EQ(stats.at("pairs_final"), 1);
    EXPECT_EQ(stats.at("pairs_interactive"), 1);
    EXPECT_EQ(stats.at("pairs_coalesced"), 2) << "4 views, answered by pairs of 2 seqs";
    EXPECT_EQ(stats.at("bytes_sent"), 4000);
    EXPECT_EQ(stats.at("interactive_by_setting"), json({{"s2p1", 1}}));
    EXPECT_EQ(stats.at("last_setting"), 0);
    EXPECT_TRUE(stats.at("last_error_counts").is_null());
    EXPECT_DOUBLE_EQ(stats.at("render_ms_mean").get<double>(), 3.0);
    EXPECT_DOUBLE_EQ(stats.at("encode_ms_mean").get<double>(), 1.0);
    EXPECT_DOUBLE_EQ(stats.at("uptime_s").get<double>(), 2.5);
    EXPECT_EQ(mMetrics.pairsFinal.load(), 1u);
    EXPECT_EQ(mMetrics.pairsInteractive.load(), 1u);
    EXPECT_EQ(mMetrics.bytesSent.load(), 4000u);
    EXPECT_EQ(mMetrics.interactiveBySetting[1].load(), 1u);
}

TEST_F(SessionProtocolTest, AcksMeasureTheDeliveryAndALyingAckIsAnErrorAndTheSessionGoesOn) {
    SessionState s = startSession();
    send(s, {{"type", "open"}, {"volume", "phantom-64x64x16"}});
    replies(s);
    send(s, {{"type", "view"}, {"seq", 2}, {"view", {{"zoom", 1.5}}}});
    auto encoded = std::make_shared<session::EncodedPair>();
    mProtocol->pairSent(s, mProtocol->frameHeaderFor(s, {encoded, 2, 0}), 1000, mNow);
    mNow += 40ms;
    send(s, {{"type", "ack"}, {"seq", 2}});
    EXPECT_TRUE(s.textOut.empty()) << "an honest ack has no reply";
    // Acknowledged already, and one from the future: errors naming the field; the session goes on.
    for (const int lie : {2, 99}) {
        send(s, {{"type", "ack"}, {"seq", lie}});
        const json error = onlyReply(s);
        EXPECT_EQ(error.at("type"), "error");
        EXPECT_EQ(error.at("code"), "bad_field");
        EXPECT_EQ(error.at("seq"), lie);
        EXPECT_NE(error.at("message").get<std::string>().find("ack.seq"), std::string::npos);
    }
    send(s, {{"type", "stats"}});
    const json stats = onlyReply(s);
    EXPECT_EQ(stats.at("link").at("acks"), 1);
    EXPECT_DOUBLE_EQ(stats.at("link").at("ack_delay_ms").get<double>(), 40.0);
    EXPECT_EQ(mSubmitted.back().request.seq, 2u) << "the session still renders";
}

TEST_F(SessionProtocolTest, AClientThatNeverAcksCostsABoundedMemory) {
    SessionState s = startSession();
    send(s, {{"type", "open"}, {"volume", "phantom-64x64x16"}});
    replies(s);
    auto encoded = std::make_shared<session::EncodedPair>();
    for (int i = 0; i < 200; ++i) {
        mProtocol->pairSent(s, mProtocol->frameHeaderFor(s, {encoded, 0, 0}), 1000, mNow);
    }
    EXPECT_EQ(s.unacked.size(), SessionProtocol::MAX_UNACKED_PAIRS);
    send(s, {{"type", "stats"}});
    EXPECT_TRUE(onlyReply(s).at("link").at("ack_delay_ms").is_null());
}

TEST_F(SessionProtocolTest, ARenderFailureIsAnErrorForTheSessionsLastSeq) {
    SessionState s = startSession();
    send(s, {{"type", "open"}, {"volume", "phantom-64x64x16"}, {"seq", 9}});
    replies(s);
    mProtocol->renderFailed(
        s, proto::makeError(proto::ErrorCode::BackendError, "glDrawArrays: GL_CONTEXT_LOST"));
    const json e = onlyReply(s);
    EXPECT_EQ(e.at("code"), "backend_error");
    EXPECT_EQ(e.at("seq"), 9);
    EXPECT_EQ(e.at("message"), "glDrawArrays: GL_CONTEXT_LOST");
}

}  // namespace
}  // namespace slabcast::net
