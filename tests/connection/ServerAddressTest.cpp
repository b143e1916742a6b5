// Where a client connects and how it says who it is (client/connection ServerAddress.hpp): the URL,
// the query arguments on the path, the token's subprotocol.

#include <gtest/gtest.h>

#include "slabcast/connection/ServerAddress.hpp"

namespace slabcast::connection {
namespace {

TEST(ServerAddressTest, UrlsGiveHostPortTlsAndPath) {
    struct Case {
        const char* url;
        const char* host;
        int port;
        bool tls;
        const char* path;
    };
    for (const Case& c : {Case{"ws://127.0.0.1:8770", "127.0.0.1", 8770, false, "/stream"},
                          Case{"wss://[::1]/elsewhere?x=1", "::1", 443, true, "/elsewhere?x=1"}}) {
        SCOPED_TRACE(c.url);
        auto address = parseServerAddress(c.url);
        ASSERT_TRUE(address.hasValue());
        EXPECT_EQ(address->host, c.host);
        EXPECT_EQ(address->port, c.port);
        EXPECT_EQ(address->tls, c.tls);
        EXPECT_EQ(address->path, c.path);
    }
}

TEST(ServerAddressTest, BadUrlsNameWhatIsWrong) {
    auto scheme = parseServerAddress("http://host:1");
    ASSERT_FALSE(scheme.hasValue());
    EXPECT_NE(scheme.error().message.find("ws://HOST:PORT"), std::string::npos);
    auto port = parseServerAddress("ws://host:70000");
    ASSERT_FALSE(port.hasValue());
    EXPECT_NE(port.error().message.find("1..65535, got \"70000\""), std::string::npos);
    EXPECT_FALSE(parseServerAddress("ws://:80").hasValue());
    EXPECT_FALSE(parseServerAddress("ws://[::1:80").hasValue());
}

TEST(ServerAddressTest, TheVolumeGoesIntoThePathsQuery) {
    EXPECT_EQ(pathWithVolume("/stream", "chest-ct_1"), "/stream?volume=chest-ct_1");
    EXPECT_EQ(pathWithVolume("/stream?token=t", "a"), "/stream?token=t&volume=a");
    EXPECT_EQ(pathWithVolume("/stream", "a b&c"), "/stream?volume=a%20b%26c");
    auto address = parseServerAddress("ws://127.0.0.1:8770");
    ASSERT_TRUE(address.hasValue());
    EXPECT_EQ(pathWithVolume(address->path, "x"), "/stream?volume=x");
    EXPECT_EQ(pathWithQuery(pathWithQuery("/stream", "token", "s3cret"), "volume", "v"),
              "/stream?token=s3cret&volume=v");
}

TEST(ServerAddressTest, TheTokenTravelsAsASecondSubprotocol) {
    EXPECT_EQ(subprotocolsWithToken(""), "slabcast");
    EXPECT_EQ(subprotocolsWithToken("s3cret"), "slabcast, slabcast.token.s3cret");
    EXPECT_TRUE(isValidToken("A-z_0.9~!#$%&'*+^`|"));
    EXPECT_TRUE(isValidToken(""));
    EXPECT_FALSE(isValidToken("two words"));
    EXPECT_FALSE(isValidToken("a,b"));
    EXPECT_FALSE(isValidToken("new\nline"));
}

}  // namespace
}  // namespace slabcast::connection
