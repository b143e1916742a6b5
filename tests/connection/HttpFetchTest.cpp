// The clients' HTTP GET (client/connection fetchHttp) against a real slabcast-server on 127.0.0.1:
// /metrics answers 200 with the Prometheus text, an unknown path answers with its status, and no
// server or a server that never answers is an error within the timeout.

#include <gtest/gtest.h>

#include "ConnectionTestSupport.hpp"
#include "ServerProcess.hpp"
#include "slabcast/connection/HttpFetch.hpp"

namespace slabcast::connection {
namespace {

using slabcast::testing::ServerProcess;
using namespace std::chrono_literals;

const std::vector<std::string> BASE_ARGS = {"--volume", "phantom:64x64x16", "--backend", "reference"};

// GET path from 127.0.0.1:port, with this Origin (none when empty) and timeout.
proto::Result<HttpResponse> get(int port, const std::string& path = "/", const std::string& origin = {},
                                std::chrono::milliseconds timeout = 5s) {
    HttpRequest request;
    request.port = port;
    request.path = path;
    request.origin = origin;
    request.timeout = timeout;
    return fetchHttp(request);
}

TEST(HttpFetchTest, MetricsAnswerWithTheirText) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    auto response = get(server.port(), "/metrics", "127.0.0.1");
    ASSERT_TRUE(response.hasValue()) << response.error().message;
    EXPECT_EQ(response->status, 200);
    EXPECT_NE(response->body.find("slabcast_"), std::string::npos) << response->body;
}

TEST(HttpFetchTest, AnUnknownPathIsAnAnswerWithItsStatus) {
    ServerProcess server(BASE_ARGS);
    ASSERT_GT(server.port(), 0);
    auto response = get(server.port(), "/no-such-page");
    ASSERT_TRUE(response.hasValue()) << response.error().message;
    EXPECT_EQ(response->status, 404);
}

TEST(HttpFetchTest, NoServerIsAnError) {
    LoopbackPort refusing(false);
    ASSERT_GT(refusing.port(), 0);
    auto response = get(refusing.port());
    ASSERT_FALSE(response.hasValue());
    EXPECT_EQ(response.error().code, proto::ErrorCode::IoError);
    EXPECT_FALSE(response.error().message.empty());
}

TEST(HttpFetchTest, ASilentServerIsAnErrorAtTheTimeout) {
    LoopbackPort silent(true);
    ASSERT_GT(silent.port(), 0);
    auto response = get(silent.port(), "/", {}, 300ms);
    ASSERT_FALSE(response.hasValue());
    EXPECT_NE(response.error().message.find("no answer in"), std::string::npos) << response.error().message;
}

}  // namespace
}  // namespace slabcast::connection
