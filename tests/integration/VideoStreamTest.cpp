// The h264 interactive stream through the real server (issue 24 part 2): a client that offers h264
// (settings interactive_encoding, its name listed in hello's encodings) gets h264 interactive pairs
// that decode in order, starting at a keyframe, within 2 counts of the lossless final of the same
// view, while its finals stay zstd_delta; a client that does not offer it never gets it; a keyframe
// request is answered with an IDR, and a spam of them is bounded (the command bucket, and at most one
// IDR a keyframe_interval_ms); a decoder that joins late asks for a keyframe and recovers; a client
// that goes back to jpeg gets jpeg (and a new stream, from a keyframe, when it returns); a 16-bit view
// gets its final encoding; a reader that stops reading for a while still decodes every frame it gets;
// a client whose acks stop gets jpeg.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "AdaptiveQualitySupport.hpp"
#include "IntegrationSupport.hpp"
#include "ServerProcess.hpp"
#include "slabcast/connection/StreamDecoder.hpp"

namespace slabcast::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

// Full-size accurate interactive pairs (scale 1, no targets): what h264 loses is all the error.
ServerProcess videoServer() {
    return ServerProcess(cpuServer({"--idle-final-ms", "400", "--interactive-scale", "1"}));
}

// Greets, asks for `interactive` (empty: the defaults) and opens the small phantom at size x size an
// eye, up to its first final pair.
std::unique_ptr<TestClient> openWith(int port, const std::string& interactive, int bits = 8, int size = 128) {
    auto [client, hello] = connectAndGreet(port);
    if (!client) {
        return nullptr;
    }
    const auto encodings = hello.at("encodings").get<std::vector<std::string>>();
    EXPECT_NE(std::find(encodings.begin(), encodings.end(), "h264"), encodings.end()) << hello.dump();
    if (!interactive.empty()) {
        client->sendJson({{"type", "settings"}, {"interactive_encoding", interactive}});
        auto reply = nextOfType(*client, "settings");
        EXPECT_TRUE(reply && reply->at("interactive_encoding") == interactive);
    }
    client->sendJson({{"type", "open"},
                      {"volume", SMALL_PHANTOM_ID},
                      {"view", {{"image", {{"width", size}, {"height", size}, {"bits", bits}}}}}});
    EXPECT_TRUE(waitFinal(*client, 0));
    return std::move(client);
}

// A video server and one client opened on it (openWith), with the decoder the client's frames go to.
struct VideoSession {
    ServerProcess server = videoServer();
    std::unique_ptr<TestClient> client;
    connection::StreamDecoder decoder;

    explicit VideoSession(const std::string& interactive, int bits = 8, int size = 128) {
        if (server.port() > 0) {
            client = openWith(server.port(), interactive, bits, size);
        }
    }
    bool ready() const { return server.port() > 0 && client != nullptr; }
};

// A pair as the client's connection library decodes it (the h264 stream in order).
struct Received {
    proto::FrameHeader header;
    std::optional<payload::StereoPair> images;  // none: it did not decode
};

// A drag of `commands` rotation steps from seq `first`, each sent once the pair of the one before came
// (so that every pair is interactive), then the final pair of the last; every pair read, decoded by
// `decoder` (a keyframe request sent where it asks for one).
std::vector<Received> drag(TestClient& client, connection::StreamDecoder& decoder, uint32_t first,
                           int commands) {
    std::vector<Received> out;
    const uint32_t last = first + static_cast<uint32_t>(commands) - 1;
    for (uint32_t seq = first; seq <= last; ++seq) {
        client.sendJson({{"type", "view"}, {"seq", seq}, {"view", {{"rotation", {{"y_deg", 3.0 * seq}}}}}});
        const bool waitForFinal = seq == last;
        const bool ended = [&] {
            const auto deadline = std::chrono::steady_clock::now() + 30s;
            while (std::chrono::steady_clock::now() < deadline) {
                auto m = client.next(1s);
                if (!m || !m->binary) {
                    continue;
                }
                auto pair = decoder.decode(m->data);
                auto frame = proto::decodeFrame(m->data);
                if (!frame) {
                    return false;
                }
                out.push_back({frame->header, pair ? std::optional(std::move(pair->images)) : std::nullopt});
                if (auto request = decoder.keyframeRequest(std::chrono::steady_clock::now())) {
                    client.sendText(*request);
                }
                const proto::FrameHeader& h = frame->header;
                if (h.seq == seq && (!waitForFinal || h.isFinal())) {
                    return true;
                }
            }
            return false;
        }();
        EXPECT_TRUE(ended) << "no pair of seq " << seq;
        if (!ended) {
            break;
        }
    }
    return out;
}

TEST(VideoStreamTest, AClientOfferingH264GetsDecodableVideoAndLosslessFinals) {
    VideoSession session("h264");
    ASSERT_TRUE(session.ready());
    auto& server = session.server;
    auto& client = session.client;
    auto& decoder = session.decoder;
    const auto pairs = drag(*client, decoder, 1, 12);
    ASSERT_FALSE(pairs.empty());
    int interactive = 0;
    std::optional<payload::StereoPair> lastInteractive;
    for (std::size_t i = 0; i < pairs.size(); ++i) {
        const Received& r = pairs[i];
        EXPECT_TRUE(r.images) << "pair " << i << " (seq " << r.header.seq << ") did not decode";
        if (r.header.isFinal()) {
            EXPECT_EQ(r.header.encoding, proto::Encoding::ZstdDelta);
            continue;
        }
        EXPECT_EQ(r.header.encoding, proto::Encoding::H264);
        EXPECT_EQ(r.header.rightBytes, 0u);
        EXPECT_EQ(r.header.width, 128u);
        // The stream starts with a keyframe; nothing asked for another.
        EXPECT_EQ((r.header.flags & proto::FRAME_KEYFRAME) != 0, interactive == 0) << "pair " << i;
        ++interactive;
        if (r.header.seq == 12) {
            lastInteractive = r.images;
        }
    }
    EXPECT_GE(interactive, 6);
    EXPECT_EQ(decoder.videoErrors(), 0u);
    // Against the lossless final of the same view: what the reader saw while dragging.
    ASSERT_TRUE(pairs.back().header.isFinal() && pairs.back().images);
    if (lastInteractive) {
        EXPECT_LE(meanAbsCounts(lastInteractive->left, pairs.back().images->left), 2.0);
        EXPECT_LE(meanAbsCounts(lastInteractive->right, pairs.back().images->right), 2.0);
    }
    const auto series = metricSeries(server.port());
    EXPECT_EQ(seriesValue(series, "slabcast_video_frames_replaced_total").value_or(-1), 0);
    EXPECT_GE(seriesValue(series, "slabcast_video_keyframes_total").value_or(0), 1);
}

TEST(VideoStreamTest, AClientNotOfferingItNeverGetsIt) {
    VideoSession session("");
    ASSERT_TRUE(session.ready());
    auto& client = session.client;
    auto& decoder = session.decoder;
    const auto pairs = drag(*client, decoder, 1, 6);
    ASSERT_FALSE(pairs.empty());
    for (const Received& r : pairs) {
        EXPECT_NE(r.header.encoding, proto::Encoding::H264);
        EXPECT_TRUE(r.images);
    }
}

TEST(VideoStreamTest, KeyframeRequestsAreAnsweredBoundedAndALateDecoderRecovers) {
    VideoSession session("h264");
    ASSERT_TRUE(session.ready());
    auto& server = session.server;
    auto& client = session.client;
    connection::StreamDecoder first;
    (void)drag(*client, first, 1, 3);
    // A decoder that joins now: its first frame is a P-frame, so it asks for a keyframe (drag()
    // sends the request) and decodes again from the IDR that answers it.
    connection::StreamDecoder late;
    std::vector<Received> pairs;
    for (uint32_t seq = 4; seq < 60 && (pairs.empty() || !pairs.back().images || late.videoErrors() == 0);
         seq += 4) {
        auto more = drag(*client, late, seq, 4);
        pairs.insert(pairs.end(), more.begin(), more.end());
    }
    EXPECT_GE(late.videoErrors(), 1u);
    ASSERT_FALSE(pairs.empty());
    EXPECT_TRUE(pairs.back().images) << "the late decoder never recovered";
    // A spam of requests: some are refused by the command bucket, the session goes on, and the
    // server makes at most one IDR a keyframe_interval_ms (500 ms) for them.
    const double before =
        seriesValue(metricSeries(server.port()), "slabcast_video_keyframes_total").value_or(0);
    for (int i = 0; i < 300; ++i) {
        client->sendJson({{"type", "keyframe"}});
    }
    connection::StreamDecoder fresh;  // its first frame after the spam is an IDR or waits for one
    const auto spamAt = std::chrono::steady_clock::now();
    auto after = drag(*client, fresh, 100, 16);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - spamAt).count();
    ASSERT_FALSE(after.empty());
    EXPECT_TRUE(after.back().images);
    const double keyframes =
        seriesValue(metricSeries(server.port()), "slabcast_video_keyframes_total").value_or(0) - before;
    EXPECT_GE(keyframes, 1);
    EXPECT_LE(keyframes, 2 + seconds / 0.5) << "over " << seconds << " s";
    // Still the same session: it answers.
    client->sendJson({{"type", "ping"}, {"id", 7}});
    EXPECT_TRUE(nextOfType(*client, "pong"));
}

TEST(VideoStreamTest, BackToJpegGetsJpegAndANewStreamStartsAtAKeyframe) {
    VideoSession session("h264");
    ASSERT_TRUE(session.ready());
    auto& client = session.client;
    auto& decoder = session.decoder;
    (void)drag(*client, decoder, 1, 4);
    // The client says it cannot decode h264 (after a decoder failure, say) by asking for jpeg.
    client->sendJson({{"type", "settings"}, {"interactive_encoding", "jpeg"}});
    ASSERT_TRUE(nextOfType(*client, "settings"));
    for (const Received& r : drag(*client, decoder, 10, 5)) {
        EXPECT_NE(r.header.encoding, proto::Encoding::H264) << "seq " << r.header.seq;
    }
    client->sendJson({{"type", "settings"}, {"interactive_encoding", "h264"}});
    ASSERT_TRUE(nextOfType(*client, "settings"));
    connection::StreamDecoder again;
    bool firstVideo = true;
    for (const Received& r : drag(*client, again, 20, 5)) {
        if (r.header.encoding == proto::Encoding::H264 && r.header.seq >= 20) {
            EXPECT_EQ((r.header.flags & proto::FRAME_KEYFRAME) != 0, firstVideo) << "seq " << r.header.seq;
            firstVideo = false;
        }
        EXPECT_TRUE(r.images);
    }
    EXPECT_FALSE(firstVideo);
}

// One view command, then messages up to its pair: the pair's header (acked when `ack`), and whether a
// settings message came meanwhile asking for `fallback` as the interactive encoding.
std::optional<proto::FrameHeader> step(TestClient& client, uint32_t seq, bool ack, bool& fellBack) {
    client.sendJson({{"type", "view"}, {"seq", seq}, {"view", {{"rotation", {{"y_deg", 3.0 * seq}}}}}});
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (std::chrono::steady_clock::now() < deadline) {
        auto m = client.next(1s);
        if (m && !m->binary) {
            const auto reply = json::parse(m->text, nullptr, false);
            fellBack = fellBack || (reply.value("type", "") == "settings" &&
                                    reply.value("interactive_encoding", "") == "jpeg");
            continue;
        }
        auto frame = m ? proto::decodeFrame(m->data) : proto::Result<proto::DecodedFrame>(proto::Error{});
        if (frame && ack) {
            client.sendJson({{"type", "ack"}, {"seq", frame->header.seq}});
        }
        if (frame && frame->header.seq == seq) {
            return frame->header;
        }
    }
    return std::nullopt;
}

// A client that acked its pairs and then stops while h264 frames keep coming is taken not to decode
// them: after SessionProtocol::VIDEO_UNACKED_LIMIT (30) frames it gets jpeg, and a settings message
// says so.
TEST(VideoStreamTest, AClientWhoseAcksStopGetsJpeg) {
    VideoSession session("h264");
    ASSERT_TRUE(session.ready());
    auto& client = session.client;
    bool fellBack = false;
    uint32_t seq = 1;
    for (; seq <= 3; ++seq) {
        auto h = step(*client, seq, true, fellBack);
        ASSERT_TRUE(h);
        EXPECT_EQ(h->encoding, proto::Encoding::H264);
    }
    int unacked = 0;
    for (; seq < 120 && !fellBack; ++seq) {
        auto h = step(*client, seq, false, fellBack);
        ASSERT_TRUE(h);
        unacked += h->encoding == proto::Encoding::H264;
    }
    EXPECT_TRUE(fellBack) << "no settings message after " << unacked << " unacked h264 frames";
    EXPECT_GE(unacked, 30);
    EXPECT_LE(unacked, 32);
    for (const uint32_t last = seq + 4; seq < last; ++seq) {
        auto h = step(*client, seq, false, fellBack);
        ASSERT_TRUE(h);
        EXPECT_NE(h->encoding, proto::Encoding::H264) << "seq " << seq;
    }
}

TEST(VideoStreamTest, SixteenBitViewsGetTheirFinalEncoding) {
    VideoSession session("h264", 16);
    ASSERT_TRUE(session.ready());
    auto& client = session.client;
    auto& decoder = session.decoder;
    for (const Received& r : drag(*client, decoder, 1, 4)) {
        EXPECT_EQ(r.header.encoding, proto::Encoding::ZstdDelta);
        EXPECT_EQ(r.header.bits, 16);
    }
}

TEST(VideoStreamTest, AReaderThatStopsStillDecodesEveryFrameItGets) {
    VideoSession session("h264", 8, 512);
    ASSERT_TRUE(session.ready());
    auto& server = session.server;
    auto& client = session.client;
    auto& decoder = session.decoder;
    (void)drag(*client, decoder, 1, 3);
    // Frames pile up unread: each command is sent once the server has rendered the one before (its
    // renders_total moved), until the link has held a ready pair in the outbox (the socket full) and
    // ten more commands came after that: a frame encoded meanwhile would have found the outbox full.
    client->setReading(false);
    const auto metric = [&](const char* name) {
        return seriesValue(metricSeries(server.port()), name).value_or(0);
    };
    const double heldBefore = metric("slabcast_link_pairs_held_total");
    uint32_t seq = 4;
    for (int after = 0; seq < 600 && after < 10; ++seq) {
        const double before = metric("slabcast_renders_total");
        client->sendJson({{"type", "view"}, {"seq", seq}, {"view", {{"rotation", {{"x_deg", 2.0 * seq}}}}}});
        for (int poll = 0; poll < 200 && metric("slabcast_renders_total") <= before; ++poll) {
        }
        after += metric("slabcast_link_pairs_held_total") > heldBefore ? 1 : 0;
    }
    EXPECT_GT(metric("slabcast_link_pairs_held_total"), heldBefore) << "the link never held a pair";
    client->setReading(true);
    const auto pairs = drag(*client, decoder, seq, 6);
    ASSERT_FALSE(pairs.empty());
    for (const Received& r : pairs) {
        EXPECT_TRUE(r.images) << "seq " << r.header.seq << " did not decode";
    }
    EXPECT_EQ(decoder.videoErrors(), 0u);
    EXPECT_EQ(metric("slabcast_video_frames_replaced_total"), 0);
}

}  // namespace
}  // namespace slabcast::testing
