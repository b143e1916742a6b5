// ViewerSession without a network: what it answers to hello, how it refuses another protocol version
// or an unknown volume, how view changes become commands and a reconnection restores the view; the
// h264 stream decoded in order, and a keyframe asked for when it is lost.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "LinkReadout.hpp"
#include "ViewerSession.hpp"
#include "slabcast/payload/VideoEncoder.hpp"
#include "slabcast/proto/FrameHeader.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::viewer {
namespace {

using nlohmann::json;

json hello(int version = 1) {
    return {{"type", "hello"},
            {"protocol", "slabcast"},
            {"protocol_version", version},
            {"volumes", json::array({{{"id", "a"}, {"dims", {4, 4, 4}}, {"spacing_mm", {1, 1, 2}}},
                                     {{"id", "b"}, {"dims", {4, 4, 4}}, {"spacing_mm", {1, 1, 1}}}})}};
}

// A final pair frame of two raw 2x1 eyes.
std::vector<uint8_t> tinyFinalFrame() {
    proto::FrameHeader h;
    h.width = 2;
    h.height = 1;
    h.leftBytes = 2;
    h.rightBytes = 2;
    h.flags = proto::FRAME_FINAL;
    const std::vector<uint8_t> eye{10, 20};
    return proto::encodeFrame(h, eye, eye);
}

struct Fixture {
    std::vector<json> sent;
    ViewerSession session;
    explicit Fixture(ViewerSession::Config config = {})
        : session(std::move(config), [this](std::string text) { sent.push_back(json::parse(text)); }) {}
};

TEST(ViewerSessionTest, HelloIsAnsweredWithOpenOfTheFirstVolumeAndTheWholeView) {
    Fixture f;
    f.session.onConnected();
    f.session.onText(hello().dump());
    ASSERT_EQ(f.sent.size(), 1u);
    EXPECT_EQ(f.sent[0]["type"], "open");
    EXPECT_EQ(f.sent[0]["volume"], "a");
    EXPECT_EQ(f.sent[0]["view"], proto::viewToJson(proto::View::defaults()));
    EXPECT_FALSE(f.session.fatalError());
}

TEST(ViewerSessionTest, AnotherProtocolVersionIsFatalAndNamesBothVersions) {
    Fixture f;
    f.session.onText(hello(7).dump());
    ASSERT_TRUE(f.session.fatalError());
    EXPECT_NE(f.session.fatalError()->message.find("version 7"), std::string::npos);
    EXPECT_NE(f.session.fatalError()->message.find("version 1"), std::string::npos);
    EXPECT_TRUE(f.sent.empty());
}

TEST(ViewerSessionTest, UnknownVolumeIsFatalAndListsTheCatalogue) {
    ViewerSession::Config c;
    c.volumeId = "zzz";
    Fixture f(c);
    f.session.onText(hello().dump());
    ASSERT_TRUE(f.session.fatalError());
    EXPECT_NE(f.session.fatalError()->message.find("zzz"), std::string::npos);
    EXPECT_NE(f.session.fatalError()->message.find("a, b"), std::string::npos);
}

TEST(ViewerSessionTest, ViewChangesAreCheckedLocallyAndCarryIncreasingSeqs) {
    Fixture f;
    f.session.onText(hello().dump());
    f.session.onText(json{{"type", "opened"}, {"volume", "a"}}.dump());
    auto s1 = f.session.changeView({{"window", {{"level", 10}}}});
    auto s2 = f.session.changeView({}, "bone");
    ASSERT_TRUE(s1 && s2);
    EXPECT_LT(s1.value(), s2.value());
    EXPECT_EQ(f.sent.back()["preset"], "bone");
    EXPECT_EQ(f.session.view().window.level, 400);
    const auto before = f.sent.size();
    EXPECT_FALSE(f.session.changeView({{"zoom", -3}}));
    EXPECT_EQ(f.sent.size(), before) << "an invalid patch is not sent";
}

TEST(ViewerSessionTest, APresetWithASlabSetsItsModeAndThicknessToo) {
    Fixture f;
    f.session.onText(hello().dump());
    f.session.onText(json{{"type", "opened"}, {"volume", "a"}}.dump());
    ASSERT_TRUE(f.session.changeView({}, "emphysema"));
    EXPECT_EQ(f.session.view().mode, proto::ProjectionMode::MinIp);
    ASSERT_TRUE(f.session.view().slab.thicknessMm);
    EXPECT_LT(*f.session.view().slab.thicknessMm, 10) << "emphysema: a thin MinIP";
    ASSERT_TRUE(f.session.changeView({}, "bone"));
    EXPECT_EQ(f.session.view().mode, proto::ProjectionMode::MinIp) << "a window-only preset keeps the mode";
}

TEST(ViewerSessionTest, TheFirstPairsTimeIsMeasuredFromTheFirstConnection) {
    Fixture f;
    EXPECT_FALSE(f.session.firstPairMs());
    f.session.onConnected();
    f.session.onText(hello().dump());
    ASSERT_TRUE(f.session.decodePair(tinyFinalFrame()));
    ASSERT_TRUE(f.session.firstPairMs());
    EXPECT_GE(*f.session.firstPairMs(), 0.0);
    const double first = *f.session.firstPairMs();
    f.session.onConnected();
    ASSERT_TRUE(f.session.decodePair(tinyFinalFrame()));
    EXPECT_EQ(*f.session.firstPairMs(), first) << "a reconnection does not start it again";
}

TEST(ViewerSessionTest, ReconnectionRestoresTheView) {
    Fixture f;
    f.session.onText(hello().dump());
    f.session.onText(json{{"type", "opened"}, {"volume", "a"}}.dump());
    ASSERT_TRUE(f.session.changeView({{"slab", {{"center_mm", 12.5}}}, {"mode", "minip"}}));
    f.session.onConnected();
    f.session.onText(hello().dump());
    ASSERT_EQ(f.sent.back()["type"], "open");
    EXPECT_EQ(f.sent.back()["view"]["slab"]["center_mm"], 12.5);
    EXPECT_EQ(f.sent.back()["view"]["mode"], "minip");
}

TEST(ViewerSessionTest, ServerErrorsAreKeptAndOtherTypesIgnored) {
    Fixture f;
    f.session.onText(R"({"type":"error","code":"rate_limited","message":"slow down"})");
    f.session.onText(R"({"type":"future_message","x":1})");
    f.session.onText("not json");
    const auto e = f.session.takeLastError();
    ASSERT_TRUE(e);
    EXPECT_NE(e->find("not JSON"), std::string::npos);
    EXPECT_FALSE(f.session.fatalError());
}

TEST(ViewerSessionTest, StatsAreAskedForOnceASecondWhileOpenAndTheirLinkIsKept) {
    Fixture f;
    const auto t0 = std::chrono::steady_clock::now();
    f.session.pollStats(t0);
    EXPECT_TRUE(f.sent.empty()) << "nothing before a volume is open";
    f.session.onText(hello().dump());
    f.session.onText(json{{"type", "opened"}, {"volume", "a"}}.dump());
    const std::size_t before = f.sent.size();
    f.session.pollStats(t0);
    f.session.pollStats(t0 + std::chrono::milliseconds(500));
    ASSERT_EQ(f.sent.size(), before + 1);
    EXPECT_EQ(f.sent.back(), json({{"type", "stats"}}));
    f.session.pollStats(t0 + std::chrono::milliseconds(1001));
    EXPECT_EQ(f.sent.size(), before + 2);
    EXPECT_TRUE(f.session.link().is_null());
    const json link = {{"rate_bytes_per_s", 600000},
                       {"queue_delay_ms", 12.4},
                       {"rtt_ms", 41.2},
                       {"interactive_jpeg_quality", 60}};
    f.session.onText(json{{"type", "stats"}, {"link", link}}.dump());
    EXPECT_EQ(f.session.link(), link);
}

TEST(ViewerSessionTest, TheLinkLineSaysWhatTheServerMeasuredAndWhatCame) {
    const json link = {{"rate_bytes_per_s", 600000},
                       {"queue_delay_ms", 12.4},
                       {"rtt_ms", 41.2},
                       {"interactive_jpeg_quality", 60}};
    EXPECT_EQ(
        linkReadoutText(link, ViewerSession::Received{148000, 3.1e6}, 85),
        "link 4.8 Mbit/s, queue 12 ms, rtt 41 ms, interactive jpeg q60 (link-limited)   received 148 kB a "
        "pair, 3.1 Mbit/s");
    EXPECT_EQ(linkReadoutText({{"rate_bytes_per_s", 0}, {"rtt_ms", 0.05}, {"interactive_jpeg_quality", 85}},
                              std::nullopt, 85),
              "link not measured yet, rtt 0.1 ms, interactive jpeg q85");
    EXPECT_EQ(linkReadoutText(json(), std::nullopt, 85), "");
    EXPECT_EQ(
        linkReadoutText({{"rate_bytes_per_s", 500000}, {"queue_delay_ms", 3}, {"final_encoding", "jpeg_ls"}},
                        std::nullopt, 85),
        "link 4.0 Mbit/s, queue 3 ms, finals jpeg_ls (slow link)");
    EXPECT_EQ(linkReadoutText({{"rate_bytes_per_s", 0}, {"final_encoding", "zstd_delta"}}, std::nullopt, 85),
              "link not measured yet");
}

TEST(ViewerSessionTest, ReceivedBytesCoverTheLastSecond) {
    Fixture f;
    f.session.onText(hello().dump());
    const auto frame = tinyFinalFrame();
    ASSERT_TRUE(f.session.decodePair(frame));
    ASSERT_TRUE(f.session.decodePair(frame));
    const auto now = std::chrono::steady_clock::now();
    const auto r = f.session.received(now);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->bytesPerPair, static_cast<double>(frame.size()));
    EXPECT_EQ(r->bitsPerSecond, 2.0 * 8 * static_cast<double>(frame.size()));
    EXPECT_FALSE(f.session.received(now + std::chrono::seconds(2)));
}

// An h264 frame of a 16 x 8 pair (PROTOCOL.md "The h264 stream"), the stream's n-th frame.
std::vector<uint8_t> videoFrame(payload::VideoEncoder& encoder, int n, uint32_t seq) {
    payload::GreyImage eye{16, 8, 8, std::vector<uint16_t>(128)};
    for (std::size_t i = 0; i < eye.pixels.size(); ++i) {
        eye.pixels[i] = static_cast<uint16_t>((i * 9 + static_cast<std::size_t>(n) * 3) % 200);
    }
    auto frame = encoder.encode({eye, eye}, false, false);
    EXPECT_TRUE(frame);
    proto::FrameHeader h;
    h.width = 16;
    h.height = 8;
    h.encoding = proto::Encoding::H264;
    h.seq = seq;
    h.flags = frame->keyframe ? proto::FRAME_KEYFRAME : 0;
    h.leftBytes = static_cast<uint32_t>(frame->bytes.size());
    return proto::encodeFrame(h, frame->bytes, {});
}

// The viewer decodes the stream in order; one that joins after its keyframe asks for another once.
TEST(ViewerSessionTest, H264FramesDecodeInOrderAndALostStreamAsksForAKeyframe) {
    payload::VideoEncoder encoder;
    const auto keyframe = videoFrame(encoder, 0, 1);
    const auto next = videoFrame(encoder, 1, 2);
    Fixture f;
    f.session.onConnected();
    auto shown = f.session.decodePair(keyframe);
    ASSERT_TRUE(shown) << shown.error().message;
    EXPECT_EQ(shown->images.left.width, 16);
    EXPECT_TRUE(f.session.decodePair(next));
    EXPECT_TRUE(f.sent.empty());
    // A new connection is a new stream: a P-frame of the old one does not decode, and the session
    // asks for a keyframe (once: a second failure within the interval asks nothing).
    f.session.onConnected();
    EXPECT_FALSE(f.session.decodePair(videoFrame(encoder, 2, 3)));
    EXPECT_FALSE(f.session.decodePair(videoFrame(encoder, 3, 4)));
    ASSERT_EQ(f.sent.size(), 1u);
    EXPECT_EQ(f.sent[0], json({{"type", "keyframe"}}));
}

}  // namespace
}  // namespace slabcast::viewer
