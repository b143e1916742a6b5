// The interactive knobs through the real server: interactive_refine_counts, interactive_slice_knots
// and interactive_window_cull, each set by the server's flag and by the settings message. The hello's
// defaults and the settings reply carry each; the interactive pairs they make are full size and held
// against the float64 reference and the final pair of the same view.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include "AdaptiveQualitySupport.hpp"
#include "IntegrationSupport.hpp"
#include "ServerProcess.hpp"

namespace slabcast::testing {
namespace {

using nlohmann::json;

// Raw encodings both ways, then opens the small phantom and waits for its first final pair.
void openRaw(TestClient& client) {
    client.sendJson({{"type", "settings"}, {"encoding", "raw"}, {"interactive_encoding", "raw"}});
    client.sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}});
    auto opened = client.nextJson();
    while (opened && opened->value("type", "") == "settings") {
        opened = client.nextJson();
    }
    ASSERT_TRUE(opened);
    ASSERT_EQ(opened->at("type"), "opened") << opened->dump();
    ASSERT_TRUE(waitFinal(client, 0));
}

// How the interactive-knob tests start: a client of the server on `port` whose hello's defaults give
// `knob` the server's flag value, and which opened the small phantom with raw pairs. Null, with the
// failure recorded, when a step fails.
std::unique_ptr<TestClient> openRawWithDefault(int port, const std::string& knob, const json& value) {
    auto [client, hello] = connectAndGreet(port);
    if (!client) {
        return nullptr;
    }
    EXPECT_EQ(hello.at("defaults").at(knob), value);
    openRaw(*client);
    return ::testing::Test::HasFatalFailure() ? nullptr : std::move(client);
}

// A cpu server whose interactive pairs are full size (scale 1) with one knob's flag on, and a raw
// session of it whose hello's defaults give that knob true; a null client, with the failure
// recorded, when either fails.
struct FullSizeKnobSession {
    FullSizeKnobSession(const std::string& flag, const std::string& knob)
        : server(cpuServer({"--idle-final-ms", "300", "--interactive-scale", "1", flag})),
          client(server.port() > 0 ? openRawWithDefault(server.port(), knob, true) : nullptr) {}
    ServerProcess server;
    std::unique_ptr<TestClient> client;
};

// The settings message turns the knob to `value`, and its reply echoes it.
void expectKnobEchoed(TestClient& client, const std::string& knob, const json& value) {
    client.sendJson({{"type", "settings"}, {knob, value}});
    const auto reply = nextOfType(client, "settings");
    ASSERT_TRUE(reply);
    EXPECT_EQ(reply->at(knob), value);
}

// Sends the view patch as seq 1 and reads its interactive and final pair, up to the final one (or
// only up to the interactive one).
struct ViewPairs {
    std::optional<DecodedPair> interactive, final;
};
ViewPairs pairsOfView(TestClient& client, const json& patch, bool untilFinal = true) {
    constexpr uint32_t seq = 1;
    client.sendJson({{"type", "view"}, {"seq", seq}, {"view", patch}});
    ViewPairs out;
    readPairs(client, [&](DecodedPair& pair) {
        if (pair.header.seq == seq) {
            (pair.header.isFinal() ? out.final : out.interactive) = std::move(pair);
        }
        return untilFinal ? out.final.has_value() : out.interactive.has_value();
    });
    return out;
}

// The float64 reference's left image of this view patch on the small phantom.
payload::GreyImage referenceLeft(const json& patch) {
    ExpectedRenders expected;
    return expected.render(viewFrom(patch)).left;
}

// The share of pixels more than a count off the reference (a size mismatch fails).
double shareOffByMoreThanOne(const payload::GreyImage& got, const payload::GreyImage& ref) {
    EXPECT_EQ(got.pixels.size(), ref.pixels.size());
    std::size_t over = 0;
    for (std::size_t i = 0; i < std::min(got.pixels.size(), ref.pixels.size()); ++i) {
        over += std::abs(int(got.pixels[i]) - int(ref.pixels[i])) > 1 ? 1 : 0;
    }
    return static_cast<double>(over) / static_cast<double>(std::max<std::size_t>(ref.pixels.size(), 1));
}

// interactive_refine_counts through the settings message and the server's flag: the settings reply
// echoes it, and the cpu server's interactive pairs are then full size (refined, not upscaled) and
// within the threshold-bounded error of the float64 reference (RefinedRenderTest holds the renderer
// itself to its exact-where-cast rule).
TEST(AdaptiveQuality, RefinedInteractivePairsAreFullSizeAndNearTheReference) {
    ServerProcess server(cpuServer(
        {"--idle-final-ms", "2000", "--interactive-scale", "2", "--interactive-refine-counts", "8"}));
    ASSERT_GT(server.port(), 0);
    auto client = openRawWithDefault(server.port(), "interactive_refine_counts", 8);
    ASSERT_TRUE(client);
    const json patch = {{"image", {{"width", 64}, {"height", 48}}}, {"slab", {{"center_mm", 3.0}}}};
    // The interactive pair alone: the final comes 2 s later.
    const ViewPairs pairs = pairsOfView(*client, patch, false);
    ASSERT_TRUE(pairs.interactive) << "no interactive pair for seq 1";
    EXPECT_EQ(pairs.interactive->header.width, 64u) << "a refined pair is full size";
    EXPECT_EQ(pairs.interactive->header.height, 48u);
    EXPECT_LE(meanAbsCounts(pairs.interactive->images.left, referenceLeft(patch)), 8.0)
        << "mean error of the refined pair against the reference";
    expectKnobEchoed(*client, "interactive_refine_counts", 0);
}

// interactive_slice_knots through the server's flag and the settings message: the hello's defaults
// and the settings reply carry it; the interactive pair is full size and near the float64 reference
// (SliceKnotsTest holds the renderer to exactness for parallel rays), and the final pair of the same
// view is the accurate one (knot and accurate renders never share a render key).
TEST(AdaptiveQuality, SliceKnotInteractivePairsAreNearTheReferenceAndFinalsExact) {
    FullSizeKnobSession session("--interactive-slice-knots", "interactive_slice_knots");
    ASSERT_TRUE(session.client);
    TestClient& client = *session.client;
    // Three samples a slice: knots sample each slice once.
    const json patch = {{"image", {{"width", 64}, {"height", 48}}},
                        {"slab", {{"center_mm", 3.0}, {"thickness_mm", 20.0}, {"samples_per_slice", 3}}}};
    const ViewPairs pairs = pairsOfView(client, patch);
    ASSERT_TRUE(pairs.interactive) << "no interactive pair for seq 1";
    ASSERT_TRUE(pairs.final) << "no final pair for seq 1";
    EXPECT_EQ(pairs.interactive->header.width, 64u) << "a knot pair is full size at scale 1";
    const payload::GreyImage ref = referenceLeft(patch);
    EXPECT_LE(meanAbsCounts(pairs.interactive->images.left, ref), 4.0)
        << "the knot pair against the reference";
    EXPECT_LE(shareOffByMoreThanOne(pairs.final->images.left, ref), 0.001)
        << "the final pair is the accurate render, not the knots'";
    expectKnobEchoed(client, "interactive_slice_knots", false);
}

// interactive_window_cull through the server's flag and the settings message: the hello's defaults
// and the settings reply carry it, and since culling is exact in display counts the interactive pair
// of a mip view (full size at scale 1, raw) equals the final pair of the same view pixel for pixel,
// and the float64 reference to within a count.
TEST(AdaptiveQuality, WindowCulledInteractivePairsEqualTheFinalPairs) {
    FullSizeKnobSession session("--interactive-window-cull", "interactive_window_cull");
    ASSERT_TRUE(session.client);
    TestClient& client = *session.client;
    // The mediastinum window hides the phantom's air and lungs.
    const json patch = {{"image", {{"width", 64}, {"height", 48}}},
                        {"mode", "mip"},
                        {"window", {{"level", 40}, {"width", 400}}},
                        {"slab", {{"center_mm", 3.0}, {"thickness_mm", 20.0}, {"samples_per_slice", 3}}}};
    const ViewPairs pairs = pairsOfView(client, patch);
    ASSERT_TRUE(pairs.interactive) << "no interactive pair for seq 1";
    ASSERT_TRUE(pairs.final) << "no final pair for seq 1";
    EXPECT_EQ(pairs.interactive->header.width, 64u) << "a culled pair is full size at scale 1";
    EXPECT_EQ(pairs.interactive->images.left.pixels, pairs.final->images.left.pixels);
    EXPECT_EQ(pairs.interactive->images.right.pixels, pairs.final->images.right.pixels);
    // And the pair is the float64 reference's, to the conformance suite's one count.
    EXPECT_LE(shareOffByMoreThanOne(pairs.interactive->images.left, referenceLeft(patch)), 0.001)
        << "the culled pair against the reference";
    expectKnobEchoed(client, "interactive_window_cull", false);
}

}  // namespace
}  // namespace slabcast::testing
