#pragma once
// Shared helpers of the integration tests: opening a session, decoding pairs, the expected images.

#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "MetricsScrape.hpp"
#include "TestClient.hpp"
#include "render/ReferenceRenderer.hpp"
#include "slabcast/connection/PairDecoder.hpp"
#include "slabcast/proto/FrameHeader.hpp"
#include "slabcast/proto/ViewCodec.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::testing {

inline constexpr const char* SMALL_PHANTOM = "phantom:64x64x16";
inline constexpr const char* SMALL_PHANTOM_ID = "phantom-64x64x16";

struct DecodedPair {
    proto::FrameHeader header;
    payload::StereoPair images;
};

inline std::optional<DecodedPair> decodePair(const TestClient::Message& m) {
    auto pair = connection::decodePair(m.data);
    EXPECT_TRUE(pair.hasValue()) << (pair ? "" : pair.error().message);
    if (!pair) {
        return std::nullopt;
    }
    return DecodedPair{pair->header, std::move(pair->images)};
}

// Reads pairs until a final one with this seq; counts every pair read (also the final one).
inline std::optional<DecodedPair> waitFinal(TestClient& client, uint32_t seq, int* pairsRead = nullptr,
                                            std::vector<std::string>* texts = nullptr,
                                            std::chrono::milliseconds timeout = std::chrono::seconds(60)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
        auto m = client.nextPair(std::chrono::duration_cast<std::chrono::milliseconds>(
                                     deadline - std::chrono::steady_clock::now()),
                                 texts);
        if (!m) {
            return std::nullopt;
        }
        if (pairsRead) {
            ++*pairsRead;
        }
        auto pair = decodePair(*m);
        if (!pair) {
            return std::nullopt;
        }
        if (pair->header.isFinal() && pair->header.seq == seq) {
            return pair;
        }
    }
    return std::nullopt;
}

// Reads pairs, handing each to `read`, until `read` says that one ended the wait (true); false, with
// the failure recorded, when no pair came within the timeout or one did not decode.
inline bool readPairs(TestClient& client, const std::function<bool(DecodedPair&)>& read,
                      std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
        auto m = client.nextPair(std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now()));
        if (!m) {
            break;
        }
        auto pair = decodePair(*m);
        if (!pair) {
            return false;
        }
        if (read(*pair)) {
            return true;
        }
    }
    ADD_FAILURE() << "no pair ended the wait within " << timeout.count() << " ms";
    return false;
}

// The server's /metrics by series, `name{labels}` as the server writes them (slabcast-load's reading,
// load::parsePrometheusSeries, over connection::fetchHttp); empty, with the failure recorded, when
// the GET fails.
inline std::map<std::string, double> metricSeries(int port) {
    auto text = load::fetchMetricsText("127.0.0.1", port);
    EXPECT_TRUE(text.hasValue()) << (text ? "" : text.error().message);
    return text ? load::parsePrometheusSeries(*text) : std::map<std::string, double>{};
}

// A series' value in metricSeries' map; empty when it has none.
inline std::optional<double> seriesValue(const std::map<std::string, double>& series,
                                         const std::string& key) {
    const auto at = series.find(key);
    return at == series.end() ? std::nullopt : std::optional(at->second);
}

// The id hello lists for the volume of this display name (a file's or folder's id is opaque:
// session/Catalog.hpp); "" when hello lists none of that name.
inline std::string volumeIdNamed(const nlohmann::json& hello, const std::string& name) {
    for (const auto& v : hello.value("volumes", nlohmann::json::array())) {
        if (v.value("name", "") == name) {
            return v.at("id");
        }
    }
    return {};
}

// Reads hello, opens the volume, reads opened; leaves the first pair unread.
inline void openVolume(TestClient& client, const std::string& id = SMALL_PHANTOM_ID) {
    auto hello = client.nextJson();
    ASSERT_TRUE(hello.has_value());
    ASSERT_EQ(hello->at("type"), "hello");
    client.sendJson({{"type", "open"}, {"volume", id}});
    auto opened = client.nextJson();
    while (opened && opened->value("type", "") == "settings") {
        opened = client.nextJson();  // the reply to a settings message sent before open
    }
    ASSERT_TRUE(opened.has_value());
    ASSERT_EQ(opened->at("type"), "opened") << opened->dump();
}

// Connects and opens the volume (openVolume); null, with the failure recorded, when a step fails.
inline std::unique_ptr<TestClient> connectAndOpen(int port, const std::string& id = SMALL_PHANTOM_ID) {
    auto client = TestClient::connect(port);
    if (!client) {
        ADD_FAILURE() << "cannot connect to 127.0.0.1:" << port;
        return nullptr;
    }
    openVolume(*client, id);
    return ::testing::Test::HasFatalFailure() ? nullptr : std::move(client);
}

// Connects, asks for raw final pairs only, opens the small phantom and reads the pair of the default
// view: how every test that compares pairs bit for bit starts. Null, with the failure recorded, when
// a step fails.
inline std::unique_ptr<TestClient> openRawFinalSession(int port) {
    auto client = TestClient::connect(port);
    if (!client) {
        ADD_FAILURE() << "cannot connect to 127.0.0.1:" << port;
        return nullptr;
    }
    client->sendJson({{"type", "settings"}, {"encoding", "raw"}, {"interactive", false}});
    openVolume(*client);
    if (::testing::Test::HasFatalFailure()) {
        return nullptr;
    }
    if (!waitFinal(*client, 0)) {
        ADD_FAILURE() << "no pair for the view at open";
        return nullptr;
    }
    return client;
}

// The float64 reference's pair for a view of the small phantom: what the server's reference backend
// must send, bit for bit, in a raw (or any lossless) final pair.
class ExpectedRenders {
  public:
    ExpectedRenders() {
        auto v = volume::loadVolume(SMALL_PHANTOM);
        EXPECT_TRUE(v.hasValue());
        if (v) {
            mVolume = v.value();
            mId = mRenderer.addVolume(mVolume).value();
        }
    }
    payload::StereoPair render(const proto::View& view) {
        auto r = mRenderer.render(mId, view, render::RenderOptions{});
        EXPECT_TRUE(r.hasValue()) << (r ? "" : r.error().message);
        return r ? r.value() : payload::StereoPair{};
    }

  private:
    std::shared_ptr<const volume::Volume> mVolume;
    render::ReferenceRenderer mRenderer{2};
    int mId = 0;
};

inline proto::View viewFrom(const nlohmann::json& patch) {
    proto::View v = proto::View::defaults();
    auto r = proto::applyViewPatch(v, patch);
    EXPECT_TRUE(r.hasValue());
    return v;
}

}  // namespace slabcast::testing
