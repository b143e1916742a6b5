// Each interactive setting's error measured on the served volume (session/ErrorCalibration.hpp): the
// estimate follows measurements, the ladder's error stands until one comes, an error budget then
// picks by the measured errors, and a pair's shown error is measured as the clients show it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "session/ErrorCalibration.hpp"

using namespace slabcast;
using session::ErrorCalibration;
using session::InteractiveQuality;
using session::QualityLadder;

namespace {

// Steps: accurate (error 0), s1p2 (0.5 counts, half the cost), s2p2 (1.5, a quarter).
QualityLadder threeSteps() {
    nlohmann::json q = {{"settings", nlohmann::json::array()}};
    auto add = [&](int scale, int step, double speedup, double mean) {
        q["settings"].push_back(
            {{"variant", "cpu"},
             {"encoding", "raw"},
             {"bits", 8},
             {"scale", scale},
             {"plane_step", step},
             {"speedup", speedup},
             {"on_front", true},
             {"error", {{"mean_abs_counts", mean}, {"max_counts", 10}, {"psnr_db", 40}}}});
    };
    add(1, 1, 1, 0);
    add(1, 2, 2, 0.5);
    add(2, 2, 4, 1.5);
    auto l = QualityLadder::fromBenchJson(q, "cpu");
    EXPECT_TRUE(l.hasValue()) << l.error().message;
    return *l;
}

payload::GreyImage flat(int w, int h, uint16_t value) {
    return {w, h, 8, std::vector<uint16_t>(static_cast<std::size_t>(w) * h, value)};
}

}  // namespace

TEST(ErrorCalibration, TheLaddersErrorStandsUntilAMeasurementComes) {
    const QualityLadder l = threeSteps();
    ErrorCalibration c;
    EXPECT_EQ(c.errors(l), (std::vector<double>{0, 0.5, 1.5}));
    EXPECT_FALSE(c.measured(1));
    c.observe(2, 0.3);
    // s2p2 measured at a fifth of the ladder's error: s1p2, not measured, is scaled the same way.
    const auto e = c.errors(l);
    ASSERT_EQ(e.size(), 3u);
    EXPECT_EQ(e[0], 0);
    EXPECT_NEAR(e[1], 0.5 * 0.3 / 1.5, 1e-12);
    EXPECT_EQ(e[2], 0.3);
    EXPECT_EQ(c.samples(2), 1);
    EXPECT_EQ(c.samples(1), 0);
}

TEST(ErrorCalibration, UnmeasuredStepsAreScaledByTheGeometricMeanOfTheMeasuredRatios) {
    nlohmann::json q = {{"settings", nlohmann::json::array()}};
    const double means[] = {0, 1, 2, 4};
    for (int i = 0; i < 4; ++i) {
        q["settings"].push_back(
            {{"variant", "cpu"},
             {"encoding", "raw"},
             {"bits", 8},
             {"scale", i == 0 ? 1 : 2},
             {"plane_step", i == 0 ? 1 : i},
             {"speedup", 1 + i},
             {"on_front", true},
             {"error", {{"mean_abs_counts", means[i]}, {"max_counts", 10}, {"psnr_db", 40}}}});
    }
    auto l = QualityLadder::fromBenchJson(q, "cpu");
    ASSERT_TRUE(l) << l.error().message;
    ErrorCalibration c;
    c.observe(1, 2.0);  // twice the ladder's
    c.observe(2, 1.0);  // half the ladder's: the geometric mean of 2 and 1/2 is 1
    EXPECT_NEAR(c.errors(*l)[3], 4.0, 1e-12);
    c.observe(2, 8.0);  // now 4.5 against 2: the geometric mean of 2 and 2.25
    EXPECT_NEAR(c.errors(*l)[3], 4.0 * std::sqrt(2.0 * 2.25), 1e-12);
}

TEST(ErrorCalibration, FollowsTheNewestMeasurements) {
    ErrorCalibration c;
    c.observe(1, 1.0);
    c.observe(1, 3.0);
    EXPECT_DOUBLE_EQ(*c.measured(1), 2.0);
    c.observe(1, 3.0);
    EXPECT_DOUBLE_EQ(*c.measured(1), 2.5);
    EXPECT_EQ(c.samples(1), 3);
}

TEST(ErrorCalibration, IgnoresWhatIsNoMeasurement) {
    ErrorCalibration c;
    c.observe(0, 1.0);  // the accurate step is the reference itself
    c.observe(-1, 1.0);
    c.observe(1, -2.0);
    c.observe(1, std::numeric_limits<double>::quiet_NaN());
    EXPECT_FALSE(c.measured(0));
    EXPECT_FALSE(c.measured(1));
    EXPECT_FALSE(c.measured(7));
}

TEST(ErrorCalibration, AnErrorBudgetPicksByTheMeasuredErrors) {
    const QualityLadder l = threeSteps();
    InteractiveQuality q;
    ErrorCalibration c;
    // By the ladder, a budget of 1 count allows s1p2 at most.
    EXPECT_EQ(q.pick(l, {std::nullopt, 1.0}, c.errors(l)), 1);
    // Measured on this volume, s2p2 is 0.4 counts off: it fits the budget, and is cheaper.
    c.observe(2, 0.4);
    EXPECT_EQ(q.pick(l, {std::nullopt, 1.0}, c.errors(l)), 2);
    // And a measured 2 counts for s1p2 and s2p2 leaves only the accurate step.
    c.observe(1, 2.0);
    c.observe(2, 3.6);
    EXPECT_EQ(q.pick(l, {std::nullopt, 1.0}, c.errors(l)), 0);
}

TEST(ShownPairError, ComparesAsTheClientsShowIt) {
    payload::StereoPair accurate{flat(64, 64, 100), flat(64, 64, 100)};
    // A quarter-size pair, upscaled, 3 counts off in the left eye and exact in the right.
    payload::StereoPair interactive{flat(16, 16, 103), flat(16, 16, 100)};
    auto e = session::shownPairError(interactive, accurate, false);
    ASSERT_TRUE(e) << e.error().message;
    EXPECT_NEAR(*e, 1.5, 1e-6);
    auto mono = session::shownPairError(interactive, accurate, true);
    ASSERT_TRUE(mono) << mono.error().message;
    EXPECT_NEAR(*mono, 3.0, 1e-6);
    payload::StereoPair empty;
    EXPECT_FALSE(session::shownPairError(empty, accurate, false));
}
