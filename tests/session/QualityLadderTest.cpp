// The adaptive interactive quality's choices (session/QualityLadder.hpp): the most accurate step that
// meets a frame-time target as predicted from measured renders, the cheapest within an error budget,
// both together, and the ladder read from slabcast-bench quality's JSON.
#include <algorithm>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "BenchRows.hpp"
#include "session/QualityLadder.hpp"

using namespace slabcast;
using session::InteractiveQuality;
using session::QualityLadder;

namespace {

// A ladder with round numbers: costs 1, 0.5, 0.25, 0.1; mean errors 0, 0.5, 1.5, 3.
QualityLadder roundLadder() {
    nlohmann::json q = {{"settings", nlohmann::json::array()}};
    auto add = [&](int scale, int step, double speedup, double mean, bool front) {
        q["settings"].push_back(
            slabcast::testing::benchRow("cpu", scale, step, speedup, mean, 10 * mean, 40, front));
    };
    add(2, 2, 4, 1.5, true);
    add(1, 1, 1, 0, true);
    add(4, 4, 10, 3, true);
    add(1, 2, 2, 0.5, true);
    add(4, 1, 3, 5, false);  // off the front: left out
    q["settings"].push_back(slabcast::testing::benchRow("gl", 1, 3, 3, 0.1, 1, 50));
    auto l = QualityLadder::fromBenchJson(q, "cpu");
    EXPECT_TRUE(l.hasValue()) << l.error().message;
    return *l;
}

TEST(QualityLadder, ReadsTheBackendsFrontOrderedByErrorWithTheAccurateFirst) {
    const QualityLadder l = roundLadder();
    ASSERT_EQ(l.steps().size(), 4u);
    EXPECT_TRUE(l.steps()[0].setting.accurate());
    EXPECT_EQ(l.steps()[1].setting, (render::QualitySetting{1, 2}));
    EXPECT_EQ(l.steps()[2].setting, (render::QualitySetting{2, 2}));
    EXPECT_EQ(l.steps()[3].setting, (render::QualitySetting{4, 4}));
    EXPECT_DOUBLE_EQ(l.steps()[3].relativeCost, 0.1);
    EXPECT_EQ(l.find({2, 2}), 2);
    EXPECT_FALSE(l.find({4, 1}).has_value());
    EXPECT_EQ(l.toJson().size(), 4u);
    EXPECT_EQ(l.toJson()[2].at("setting"), "s2p2");
}

TEST(QualityLadder, ABenchFileWithoutTheAccurateSettingIsRefused) {
    nlohmann::json q = {{"settings", nlohmann::json::array()}};
    EXPECT_FALSE(QualityLadder::fromBenchJson(q, "cpu").hasValue());
    EXPECT_FALSE(QualityLadder::fromBenchJson(nlohmann::json::object(), "cpu").hasValue());
}

// A pair header names its step in one byte and stats count each step: a front longer than
// MAX_STEPS is refused with the count, not cut short.
TEST(QualityLadder, ABenchFrontLongerThanALadderHoldsIsRefused) {
    auto front = [](std::size_t settings) {
        nlohmann::json q = {{"settings", nlohmann::json::array()}};
        for (std::size_t i = 0; i < settings; ++i) {
            // s1p1, then s1p2 .. s1p8 refined at 1 .. 255 counts: distinct settings, each a bit cheaper.
            const int step = 1 + static_cast<int>(i % 8);
            q["settings"].push_back(
                {{"variant", "cpu"},
                 {"encoding", "raw"},
                 {"bits", 8},
                 {"scale", i == 0 ? 1 : 2},
                 {"plane_step", i == 0 ? 1 : step},
                 {"refine_counts", i == 0 ? 0 : static_cast<int>(i)},
                 {"speedup", 1.0 + static_cast<double>(i)},
                 {"on_front", true},
                 {"error",
                  {{"mean_abs_counts", 0.1 * static_cast<double>(i)}, {"max_counts", 10}, {"psnr_db", 40}}}});
        }
        return q;
    };
    const auto full = QualityLadder::fromBenchJson(front(QualityLadder::MAX_STEPS), "cpu");
    ASSERT_TRUE(full.hasValue()) << full.error().message;
    EXPECT_EQ(full->steps().size(), QualityLadder::MAX_STEPS);
    const auto over = QualityLadder::fromBenchJson(front(QualityLadder::MAX_STEPS + 1), "cpu");
    ASSERT_FALSE(over.hasValue());
    EXPECT_NE(over.error().message.find(std::to_string(QualityLadder::MAX_STEPS + 1) + " settings"),
              std::string::npos)
        << over.error().message;
    // Every built-in ladder fits, with room for the counters' "other" slot.
    EXPECT_LE(QualityLadder::builtIn("cpu").steps().size(), QualityLadder::MAX_STEPS);
}

TEST(InteractiveQuality, PicksTheMostAccurateStepThatMeetsTheFrameTime) {
    const QualityLadder l = roundLadder();
    InteractiveQuality q;
    const InteractiveQuality::Target t{33.0, std::nullopt};
    EXPECT_EQ(q.pick(l, t), 3);  // nothing measured: the cheapest, so the first pair comes soon
    q.observe(l, 3, 10.0);       // step 3 (cost 0.1) took 10 ms: the accurate cast costs 100 ms
    EXPECT_DOUBLE_EQ(q.accurateMsEstimate(), 100.0);
    EXPECT_EQ(q.pick(l, t), 2);  // 25 ms <= 33; step 1 would take 50
    q.observe(l, 2, 5.0);        // the view got cheaper (20 ms accurate): smoothed to 60
    EXPECT_DOUBLE_EQ(q.accurateMsEstimate(), 60.0);
    EXPECT_EQ(q.pick(l, t), 1);  // step 1 (cost 0.5): 30 ms
    q.observe(l, 1, 10.0);       // as predicted for 20 ms: 40
    q.observe(l, 2, 5.0);
    q.observe(l, 2, 5.0);
    EXPECT_LT(q.accurateMsEstimate(), 33.0);
    EXPECT_EQ(q.pick(l, t), 0);  // the accurate setting meets it now
}

TEST(InteractiveQuality, AnErrorBudgetBuysTheCheapestStepWithinIt) {
    const QualityLadder l = roundLadder();
    InteractiveQuality q;
    EXPECT_EQ(q.pick(l, {std::nullopt, 1.5}), 2);
    EXPECT_EQ(q.pick(l, {std::nullopt, 0.4}), 0);
    EXPECT_EQ(q.pick(l, {std::nullopt, 100.0}), 3);
}

TEST(InteractiveQuality, WithBothTheTimeIsMetWithinTheBudget) {
    const QualityLadder l = roundLadder();
    InteractiveQuality q;
    q.observe(l, 0, 400.0);  // an expensive view: only step 3 (40 ms) comes near 33 ms
    EXPECT_EQ(q.pick(l, {33.0, std::nullopt}), 3);
    // The budget of 1.5 counts rules step 3 out: the cheapest within it, though it misses the time.
    EXPECT_EQ(q.pick(l, {33.0, 1.5}), 2);
    EXPECT_EQ(q.pick(l, {200.0, 1.5}), 1);  // 200 ms is met by step 1 (cost 0.5)
}

TEST(InteractiveQuality, IgnoresImpossibleObservations) {
    const QualityLadder l = roundLadder();
    InteractiveQuality q;
    q.observe(l, 9, 10.0);
    q.observe(l, -1, 10.0);
    q.observe(l, 1, 0.0);
    EXPECT_EQ(q.accurateMsEstimate(), 0.0);
}

TEST(QualityLadder, TheBuiltInLaddersStartAccurateAndGetCheaper) {
    for (const std::string backend : {"", "cpu", "gl", "reference"}) {
        const QualityLadder l = backend.empty() ? QualityLadder::builtIn() : QualityLadder::builtIn(backend);
        ASSERT_GE(l.steps().size(), 3u) << backend;
        EXPECT_TRUE(l.steps()[0].setting.accurate()) << backend;
        EXPECT_DOUBLE_EQ(l.steps()[0].relativeCost, 1.0) << backend;
        double cheapestYet = 1;
        for (std::size_t i = 1; i < l.steps().size(); ++i) {
            const std::string name = render::name(l.steps()[i].setting);
            EXPECT_FALSE(l.steps()[i].setting.accurate()) << backend << " " << name;
            EXPECT_GE(l.steps()[i].meanErrorCounts, l.steps()[i - 1].meanErrorCounts)
                << backend << " " << name;
            // Each step is cheaper than every more accurate one (a front), but for the cpu's s2p1,
            // kept off the front for fixed half-size settings (QualityLadder.cpp).
            if (!(backend == "cpu" && name == "s2p1")) {
                EXPECT_LE(l.steps()[i].relativeCost, cheapestYet) << backend << " " << name;
            }
            cheapestYet = std::min(cheapestYet, l.steps()[i].relativeCost);
            EXPECT_EQ(render::parseName(render::name(l.steps()[i].setting)), l.steps()[i].setting);
        }
    }
}

// Only the cpu backend renders refined, slice-knot and window-culled settings as measured (the others
// render them accurately, at the accurate cost), so only its ladder has them; it has each kind.
TEST(QualityLadder, OnlyTheCpuLadderHasTheCpuOnlySettings) {
    auto cpuOnly = [](const render::QualitySetting& s) {
        return s.refines() || s.slicePlanes || s.windowCulled;
    };
    for (const std::string backend : {"gl", "reference", "auto"}) {
        EXPECT_EQ(QualityLadder::builtIn(backend).toJson(), QualityLadder::builtIn().toJson()) << backend;
    }
    const QualityLadder portable = QualityLadder::builtIn();
    for (const session::LadderStep& step : portable.steps()) {
        EXPECT_FALSE(cpuOnly(step.setting)) << render::name(step.setting);
    }
    bool refined = false, knots = false, culled = false;
    const QualityLadder cpu = QualityLadder::builtIn("cpu");
    for (const session::LadderStep& step : cpu.steps()) {
        refined = refined || step.setting.refines();
        knots = knots || step.setting.slicePlanes;
        culled = culled || step.setting.windowCulled;
    }
    EXPECT_TRUE(refined && knots && culled);
    // The off-front s2p1 is never picked, whatever the target or budget.
    const auto s2p1 = cpu.find({2, 1});
    ASSERT_TRUE(s2p1);
    for (double accurateMs : {1.0, 10.0, 40.0, 200.0}) {
        InteractiveQuality q;
        q.observe(cpu, 0, accurateMs);
        for (double frameMs = 0.5; frameMs < 250; frameMs *= 1.1) {
            EXPECT_NE(q.pick(cpu, {frameMs, std::nullopt}), *s2p1) << accurateMs << " " << frameMs;
        }
        for (double budget = 0; budget < 6; budget += 0.05) {
            EXPECT_NE(q.pick(cpu, {std::nullopt, budget}), *s2p1) << budget;
            EXPECT_NE(q.pick(cpu, {accurateMs * 0.5, budget}), *s2p1) << budget;
        }
    }
    const auto s1p1w = cpu.find(*render::parseName("s1p1w"));
    ASSERT_TRUE(s1p1w);
    // Where the accurate step meets the time, the exact s1p1w does too, for less; a refined step
    // reported below a lossy encoding's loss is not "as accurate" (its bench error is not 0).
    InteractiveQuality fast;
    fast.observe(cpu, 0, 5.0);
    EXPECT_EQ(fast.pick(cpu, {33.0, std::nullopt}), *s1p1w);
    std::vector<double> lossy(cpu.steps().size(), 2.4);
    lossy[static_cast<std::size_t>(*cpu.find(*render::parseName("s4r16k")))] = 1.7;
    EXPECT_EQ(fast.pick(cpu, {33.0, std::nullopt}, lossy), *s1p1w);
    // Window culling is exact: its step's error is the accurate step's.
    EXPECT_EQ(cpu.steps()[static_cast<std::size_t>(*s1p1w)].meanErrorCounts, 0.0);
}

}  // namespace
