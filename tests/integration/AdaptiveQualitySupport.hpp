#pragma once
// What the adaptive-quality tests (AdaptiveQualityTest) and the interactive-knob tests
// (InteractiveKnobsTest) both do against the real server: start it on the cpu backend, greet it,
// read its replies by type, and compare a pair's image with the float64 reference's.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "IntegrationSupport.hpp"
#include "TestClient.hpp"

namespace slabcast::testing {

// slabcast-server's arguments for the small phantom on the cpu backend, and these flags.
inline std::vector<std::string> cpuServer(const std::vector<std::string>& flags) {
    std::vector<std::string> args{"--volume", SMALL_PHANTOM, "--backend", "cpu"};
    args.insert(args.end(), flags.begin(), flags.end());
    return args;
}

// A client of the server on `port` and the hello it read; a null client, with the failure recorded,
// when it cannot connect or no hello comes.
struct Greeted {
    std::unique_ptr<TestClient> client;
    nlohmann::json hello;
};
inline Greeted connectAndGreet(int port) {
    Greeted out{TestClient::connect(port), nlohmann::json()};
    auto hello = out.client ? out.client->nextJson() : std::nullopt;
    if (!hello) {
        ADD_FAILURE() << (out.client ? "no hello" : "cannot connect");
        out.client.reset();
        return out;
    }
    out.hello = std::move(*hello);
    return out;
}

// The next text message of this type (messages of other types before it are skipped).
inline std::optional<nlohmann::json> nextOfType(
    TestClient& client, const std::string& type,
    std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
        auto m = client.nextJson(std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now()));
        if (!m || m->value("type", "") == type) {
            return m;
        }
    }
    return std::nullopt;
}

// The mean absolute difference in counts of two images of one size (a size mismatch fails).
inline double meanAbsCounts(const payload::GreyImage& got, const payload::GreyImage& ref) {
    EXPECT_EQ(got.pixels.size(), ref.pixels.size());
    double sum = 0;
    for (std::size_t i = 0; i < std::min(got.pixels.size(), ref.pixels.size()); ++i) {
        sum += std::abs(int(got.pixels[i]) - int(ref.pixels[i]));
    }
    return sum / static_cast<double>(std::max<std::size_t>(ref.pixels.size(), 1));
}

}  // namespace slabcast::testing
