// slabcast-server --config FILE: CLI11 reads a TOML/INI file whose keys are the long option names.
// The shipped configurations (deploy/slabcast.conf for systemd, deploy/k8s/base/slabcast.conf for the
// cluster) start the real server, with only their paths and address overridden on the command line
// (which wins over the file); an unknown key is a configuration error (exit 2); values from a file
// take effect.

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "ServerProcess.hpp"
#include "TestClient.hpp"

namespace slabcast::testing {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

struct Scratch {
    fs::path dir;
    Scratch() {
        char pattern[] = "/tmp/slabcast-config-XXXXXX";
        dir = mkdtemp(pattern);
    }
    ~Scratch() {
        std::error_code ignored;
        fs::remove_all(dir, ignored);
    }
    fs::path write(const std::string& name, const std::string& text) const {
        std::ofstream(dir / name) << text;
        return dir / name;
    }
};

class ShippedConfig : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedConfig, StartsTheServerWithItsPathsOverridden) {
    const fs::path config = fs::path(SLABCAST_SOURCE_DIR) / GetParam();
    ASSERT_TRUE(fs::exists(config)) << config;
    Scratch s;
    fs::create_directories(s.dir / "catalog");
    const fs::path token = s.write("token", "s3cret\n");
    fs::permissions(token, fs::perms::owner_read | fs::perms::owner_write);  // others may not read it
    // The file's bind, port, catalog, token-file, audit-log and web-root are the deployment's; here
    // they are loopback, any port, an empty catalogue folder, a scratch token and log. Every other key
    // is the file's.
    ServerProcess server({"--config", config.string(), "--catalog", (s.dir / "catalog").string(),
                          "--token-file", token.string(), "--audit-log", (s.dir / "audit.log").string(),
                          "--web-root", s.dir.string(), "--volume", "phantom:32x32x8", "--backend", "cpu"});
    ASSERT_GT(server.port(), 0);
    EXPECT_EQ(httpGet(server.port(), "/readyz").status, 200);
    EXPECT_EQ(httpGet(server.port(), "/metrics").status, 401)
        << "a server with tokens shows /metrics to bearers only";
    EXPECT_NE(httpGetBearer(server.port(), "/metrics", "s3cret")
                  .body.find("slabcast_volume_sessions{volume=\"phantom-32x32x8\"}"),
              std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Deploy, ShippedConfig,
                         ::testing::Values("deploy/slabcast.conf", "deploy/container/slabcast.conf",
                                           "deploy/k8s/base/slabcast.conf"));

TEST(ConfigFile, ValuesFromTheFileTakeEffect) {
    Scratch s;
    const fs::path config = s.write("server.toml",
                                    "# a test configuration\n"
                                    "volume = [\"phantom:32x32x8\", \"phantom:40x40x8\"]\n"
                                    "max-sessions = 1\n"
                                    "backend = \"cpu\"\n"
                                    "log-level = \"warn\"\n");
    ServerProcess server({"--config", config.string()});
    ASSERT_GT(server.port(), 0);
    const std::string metrics = httpGet(server.port(), "/metrics").body;
    EXPECT_NE(metrics.find("slabcast_volume_sessions{volume=\"phantom-40x40x8\"}"), std::string::npos)
        << metrics;
    EXPECT_NE(metrics.find("backend=\"cpu\""), std::string::npos);
    // max-sessions = 1: with one session open, the next websocket is refused as full.
    auto first = TestClient::connect(server.port());
    ASSERT_TRUE(first);
    ASSERT_TRUE(first->nextJson());
    const HttpReply second = httpRequest(server.port(), websocketUpgradeRequest(), 5s);
    EXPECT_EQ(second.status, 503);
    EXPECT_NE(second.body.find("all 1 sessions"), std::string::npos) << second.body;
}

TEST(ConfigFile, AnUnknownKeyIsAConfigurationError) {
    Scratch s;
    const fs::path config = s.write("typo.toml", "max-sesions = 4\n");
    const ProgramResult r = runProgram({ServerProcess::serverPath(), "--config", config.string()}, 30s);
    EXPECT_EQ(r.status, 2);
    const fs::path missing = s.dir / "missing.toml";
    EXPECT_EQ(runProgram({ServerProcess::serverPath(), "--config", missing.string()}, 30s).status, 2);
}

}  // namespace
}  // namespace slabcast::testing
