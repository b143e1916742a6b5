// The clients' websocket (client/connection WebSocketConnection) against a real slabcast-server on
// 127.0.0.1 (--port 0, its readiness line waited for): the token as a subprotocol, the origin, a
// refusal's HTTP status, pairs through the payload decoder, the message limit, close, and the
// reconnection with its back-off, per loss and until a server is back.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ConnectionTestSupport.hpp"
#include "ServerProcess.hpp"
#include "slabcast/connection/PairDecoder.hpp"
#include "slabcast/connection/ServerAddress.hpp"
#include "slabcast/proto/ReconnectBackoff.hpp"

namespace slabcast::connection {
namespace {

using nlohmann::json;
using slabcast::testing::ServerProcess;
using namespace std::chrono_literals;

const std::vector<std::string> BASE_ARGS = {"--volume", "phantom:64x64x16", "--backend", "reference"};
constexpr const char* VOLUME_ID = "phantom-64x64x16";

std::vector<std::string> withArgs(std::vector<std::string> extra) {
    std::vector<std::string> a = BASE_ARGS;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
}

// A context of its own and one connection in it to 127.0.0.1:port, with the options `adjust` sets,
// opened; `r` records what its handler is told. The test's thread services the context (until()).
class OneConnection {
  public:
    explicit OneConnection(int port, const std::function<void(WebSocketConnection::Options&)>& adjust = {})
        : context(makeContext()) {
        if (!context) {
            return;
        }
        WebSocketConnection::Options o;
        o.port = port;
        if (adjust) {
            adjust(o);
        }
        c = std::make_unique<WebSocketConnection>(*context, o, r.handler());
        c->open();
    }
    bool made() const { return c != nullptr; }
    bool until(const std::function<bool()>& done) { return serviceUntil(*context, done); }

    Recorder r;  // before the connection, whose handler points into it
    std::unique_ptr<ClientContext> context;
    std::unique_ptr<WebSocketConnection> c;
};

std::string openMessage(int width, int height) {
    return json{{"type", "open"},
                {"volume", VOLUME_ID},
                {"view", {{"image", {{"width", width}, {"height", height}}}}}}
        .dump();
}

TEST(WebSocketConnectionTest, TheTokenTravelsAsASubprotocolAndPairsDecode) {
    ServerProcess server(withArgs({"--token", "s3cret"}));
    ASSERT_GT(server.port(), 0);
    OneConnection one(server.port(), [](auto& o) { o.subprotocols = subprotocolsWithToken("s3cret"); });
    ASSERT_TRUE(one.made());
    auto& r = one.r;
    ASSERT_TRUE(one.until([&] { return !r.texts.empty() || !r.losses.empty(); }));
    ASSERT_EQ(r.opened, 1);
    ASSERT_TRUE(one.c->isOpen());
    EXPECT_EQ(json::parse(r.texts.front()).at("type"), "hello");
    one.c->sendText(json{{"type", "settings"}, {"encoding", "png"}, {"interactive", false}}.dump());
    one.c->sendText(openMessage(48, 40));
    ASSERT_TRUE(one.until([&] { return !r.messages.empty() || !r.losses.empty(); }));
    ASSERT_FALSE(r.messages.empty());
    auto pair = decodePair(r.messages.front());
    ASSERT_TRUE(pair.hasValue()) << pair.error().message;
    EXPECT_EQ(pair->header.width, 48u);
    EXPECT_EQ(pair->header.encoding, proto::Encoding::Png);
    EXPECT_EQ(pair->images.left.width, 48);
    EXPECT_EQ(pair->images.right.height, 40);
    EXPECT_TRUE(r.losses.empty());
}

TEST(WebSocketConnectionTest, AWrongTokenIsAFailureThatIsNotRetriedWithoutAttempts) {
    ServerProcess server(withArgs({"--token", "s3cret"}));
    ASSERT_GT(server.port(), 0);
    OneConnection one(server.port(), [](auto& o) { o.subprotocols = subprotocolsWithToken("guess"); });
    ASSERT_TRUE(one.made());
    const auto& r = one.r;
    ASSERT_TRUE(one.until([&] { return !r.losses.empty(); }));
    EXPECT_EQ(r.opened, 0);
    EXPECT_TRUE(r.losses.front().failedToConnect);
    EXPECT_FALSE(r.losses.front().why.empty());
    EXPECT_FALSE(r.losses.front().retrying);
    EXPECT_FALSE(one.c->isOpen());
}

TEST(WebSocketConnectionTest, ARefusedHandshakeCarriesItsHttpStatus) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    OneConnection one(server.port(), [](auto& o) { o.path = pathWithVolume("/stream", "no-such-volume"); });
    ASSERT_TRUE(one.made());
    const auto& r = one.r;
    ASSERT_TRUE(one.until([&] { return !r.losses.empty(); }));
    EXPECT_TRUE(r.losses.front().failedToConnect);
    EXPECT_EQ(r.losses.front().httpStatus, 404u) << r.losses.front().why;
}

TEST(WebSocketConnectionTest, TheOriginIsSent) {
    ServerProcess server(withArgs({"--allow-origin", "http://viewer.example"}));
    ASSERT_GT(server.port(), 0);
    auto context = makeContext();
    ASSERT_TRUE(context);
    Recorder good;
    Recorder evil;
    WebSocketConnection::Options o;
    o.port = server.port();
    o.origin = "viewer.example";  // lws's client writes Origin: http://<this>
    WebSocketConnection a(*context, o, good.handler());
    o.origin = "evil.example";
    WebSocketConnection b(*context, o, evil.handler());
    a.open();
    b.open();
    ASSERT_TRUE(serviceUntil(*context, [&] { return !good.texts.empty() && !evil.losses.empty(); }));
    EXPECT_EQ(good.opened, 1);
    EXPECT_EQ(evil.opened, 0);
    EXPECT_TRUE(evil.losses.front().failedToConnect);
}

TEST(WebSocketConnectionTest, AMessageOverTheLimitClosesTheConnection) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    OneConnection one(server.port(), [](auto& o) {
        o.maxMessageBytes = 64 * 1024;  // hello fits; a raw pair of two 256 x 256 eyes does not
    });
    ASSERT_TRUE(one.made());
    const auto& r = one.r;
    ASSERT_TRUE(one.until([&] { return !r.texts.empty() || !r.losses.empty(); }));
    ASSERT_EQ(r.opened, 1);
    one.c->sendText(json{{"type", "settings"}, {"encoding", "raw"}, {"interactive", false}}.dump());
    one.c->sendText(openMessage(256, 256));
    ASSERT_TRUE(one.until([&] { return !r.losses.empty(); }));
    EXPECT_TRUE(r.messages.empty());
    EXPECT_FALSE(r.losses.front().failedToConnect);
    EXPECT_TRUE(r.losses.front().tornMessage);
}

TEST(WebSocketConnectionTest, CloseIsFinalAndSaysSo) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    OneConnection one(server.port(), [](auto& o) { o.reconnect.attempts = -1; });
    ASSERT_TRUE(one.made());
    const auto& r = one.r;
    ASSERT_TRUE(one.until([&] { return r.opened == 1; }));
    one.c->close();
    ASSERT_TRUE(one.until([&] { return !r.losses.empty(); }));
    EXPECT_TRUE(r.losses.front().closedByUs);
    EXPECT_FALSE(r.losses.front().retrying);
    EXPECT_EQ(r.opened, 1);
}

TEST(WebSocketConnectionTest, AttemptsAreCountedPerLossWithTheBackoffDoubling) {
    LoopbackPort refusing(false);
    ASSERT_GT(refusing.port(), 0);
    OneConnection one(refusing.port(), [](auto& o) { o.reconnect.attempts = 2; });
    ASSERT_TRUE(one.made());
    const auto& r = one.r;
    ASSERT_TRUE(one.until([&] { return !r.losses.empty() && !r.losses.back().retrying; }));
    ASSERT_EQ(r.losses.size(), 3u);
    for (const auto& loss : r.losses) {
        EXPECT_TRUE(loss.failedToConnect);
    }
    EXPECT_EQ(r.losses[0].retryIn, proto::ReconnectBackoff::FIRST);
    EXPECT_EQ(r.losses[1].retryIn, 2 * proto::ReconnectBackoff::FIRST);
    EXPECT_FALSE(r.losses[2].retrying);
    EXPECT_EQ(r.opened, 0);
}

TEST(WebSocketConnectionTest, ItReconnectsUntilTheServerIsBackAndStartsTheBackoffAfresh) {
    auto first = std::make_unique<ServerProcess>(BASE_ARGS);
    const int port = first->port();
    ASSERT_GT(port, 0);
    OneConnection one(port, [](auto& o) { o.reconnect.attempts = -1; });
    ASSERT_TRUE(one.made());
    const auto& r = one.r;
    ASSERT_TRUE(one.until([&] { return !r.texts.empty(); }));
    first->stop();
    first.reset();
    // The close, then at least one failed attempt while nothing listens: the wait doubles.
    ASSERT_TRUE(one.until([&] { return r.losses.size() >= 2; }));
    EXPECT_FALSE(r.losses[0].failedToConnect);
    EXPECT_TRUE(r.losses[0].retrying);
    EXPECT_EQ(r.losses[0].retryIn, proto::ReconnectBackoff::FIRST);
    EXPECT_TRUE(r.losses[1].failedToConnect);
    EXPECT_EQ(r.losses[1].retryIn, 2 * proto::ReconnectBackoff::FIRST);

    ServerProcess::Options again;
    again.port = port;
    ServerProcess second(BASE_ARGS, again);
    ASSERT_EQ(second.port(), port);
    ASSERT_TRUE(one.until([&] { return r.opened == 2 && r.texts.size() == 2; }));
    EXPECT_EQ(json::parse(r.texts.back()).at("type"), "hello");
    EXPECT_EQ(one.c->currentBackoff(), proto::ReconnectBackoff::FIRST);
    for (const auto& loss : r.losses) {
        EXPECT_TRUE(loss.retrying);
    }
}

}  // namespace
}  // namespace slabcast::connection
