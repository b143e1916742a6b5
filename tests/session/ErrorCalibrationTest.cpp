// Each interactive setting's error measured on the served volume (session/ErrorCalibration.hpp): the
// estimate follows measurements, the ladder's error stands until one comes, an error budget then
// picks by the measured errors, and a pair's shown error is measured as the clients show it.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <limits>

#include <nlohmann/json.hpp>

#include "BenchRows.hpp"
#include "session/ErrorCalibration.hpp"

using namespace slabcast;
using session::ErrorCalibration;
using session::InteractiveQuality;
using session::QualityLadder;

namespace {

// A ladder of {scale, plane step, mean error} steps, the first the accurate one; cheaper as listed.
QualityLadder ladderOf(std::initializer_list<std::array<double, 3>> steps) {
    nlohmann::json q = {{"settings", nlohmann::json::array()}};
    double speedup = 1;
    for (const auto& [scale, step, mean] : steps) {
        q["settings"].push_back(
            {{"variant", "cpu"},
             {"encoding", "raw"},
             {"bits", 8},
             {"scale", static_cast<int>(scale)},
             {"plane_step", static_cast<int>(step)},
             {"speedup", speedup},
             {"on_front", true},
             {"error", {{"mean_abs_counts", mean}, {"max_counts", 10}, {"psnr_db", 40}}}});
        speedup *= 1.5;
    }
    auto l = QualityLadder::fromBenchJson(q, "cpu");
    EXPECT_TRUE(l.hasValue()) << l.error().message;
    return *l;
}

// Steps: accurate (error 0), s1p2 (0.5 counts, half the cost), s2p2 (1.5, a quarter).
QualityLadder threeSteps() {
    nlohmann::json q = {{"settings", nlohmann::json::array()}};
    auto add = [&](int scale, int step, double speedup, double mean) {
        q["settings"].push_back(slabcast::testing::benchRow("cpu", scale, step, speedup, mean));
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
    // Steps that move the same knob (the scale): s2p1 and s4p1 measured, s8p1 scaled by both.
    const QualityLadder l = ladderOf({{1, 1, 0}, {2, 1, 1}, {4, 1, 2}, {8, 1, 4}});
    ErrorCalibration c;
    c.observe(1, 2.0);  // twice the ladder's
    c.observe(2, 1.0);  // half the ladder's: the geometric mean of 2 and 1/2 is 1
    EXPECT_NEAR(c.errors(l)[3], 4.0, 1e-12);
    c.observe(2, 8.0);  // now 4.5 against 2: the geometric mean of 2 and 2.25
    EXPECT_NEAR(c.errors(l)[3], 4.0 * std::sqrt(2.0 * 2.25), 1e-12);
}

// The knobs move differently with the content: on the phantom's lung-window drags (app-bench README)
// s1p2 measured 1.76 times its ladder error and s2p1 1.37 times, so one factor for every step made a
// scaled s1p2 28 % low. Each unmeasured step takes the factor of the steps that move its knobs.
TEST(ErrorCalibration, EachKnobHasItsOwnFactor) {
    const QualityLadder l =
        ladderOf({{1, 1, 0}, {1, 2, 1.0}, {2, 1, 2.0}, {1, 4, 2.5}, {2, 2, 3.0}, {4, 1, 4.0}, {4, 4, 5.0}});
    auto at = [&](int scale, int planeStep) { return static_cast<std::size_t>(*l.find({scale, planeStep})); };
    ErrorCalibration c;
    c.observe(static_cast<int>(at(1, 2)), 1.76);  // plane step alone: 1.76 x the ladder's
    c.observe(static_cast<int>(at(2, 1)), 2.74);  // scale alone: 1.37 x
    auto e = c.errors(l);
    EXPECT_NEAR(e[at(1, 4)], 2.5 * 1.76, 1e-9);  // moves the plane step only
    EXPECT_NEAR(e[at(4, 1)], 4.0 * 1.37, 1e-9);  // moves the scale only
    // Both knobs, none such measured: the geometric mean of the two knobs' factors.
    EXPECT_NEAR(e[at(2, 2)], 3.0 * std::sqrt(1.76 * 1.37), 1e-9);
    EXPECT_NEAR(e[at(4, 4)], 5.0 * std::sqrt(1.76 * 1.37), 1e-9);
    // Once a step moving both is measured, the others that move both follow it.
    c.observe(static_cast<int>(at(2, 2)), 3.9);  // 1.3 x
    e = c.errors(l);
    EXPECT_NEAR(e[at(4, 4)], 5.0 * 1.3, 1e-9);
    EXPECT_NEAR(e[at(1, 4)], 2.5 * 1.76, 1e-9);  // unchanged: it moves the plane step only
    // A knob with nothing of its own measured takes the factor of every measured scale or plane-step step.
    ErrorCalibration scaleOnly;
    scaleOnly.observe(static_cast<int>(at(2, 1)), 2.74);
    scaleOnly.observe(static_cast<int>(at(2, 2)), 3.9);
    EXPECT_NEAR(scaleOnly.errors(l)[at(1, 2)], 1.0 * std::sqrt(1.37 * 1.3), 1e-9);
}

// On the cpu ladder, refinement and slice knots are kinds of their own: a refined step's measurement
// scales the other refined steps, not a knot step nor a scale or plane-step one, and idle calibration
// never measures window culling alone, which is exact and reports what step 0 reports.
TEST(ErrorCalibration, RefinedKnotAndCulledStepsAreKindsOfTheirOwn) {
    const QualityLadder l = QualityLadder::builtIn("cpu");
    auto at = [&](const char* name) { return *l.find(*render::parseName(name)); };
    auto ladderError = [&](const char* name) {
        return l.steps()[static_cast<std::size_t>(at(name))].meanErrorCounts;
    };
    auto error = [&](const ErrorCalibration& c, const char* name, bool lossy = false) {
        return c.errors(l, lossy).at(static_cast<std::size_t>(at(name)));
    };
    ErrorCalibration c;
    EXPECT_EQ(c.nextToMeasure(l), at("s2r4")) << "s1p1w, step 1, is exact: the first to measure is s2r4";
    c.observe(at("s4r4"), 3 * ladderError("s4r4"));
    EXPECT_NEAR(error(c, "s2r4"), 3 * ladderError("s2r4"), 1e-9);  // refined too, at either scale
    EXPECT_NEAR(error(c, "s4r16"), 3 * ladderError("s4r16"), 1e-9);
    EXPECT_EQ(error(c, "s2p1k"), ladderError("s2p1k")) << "knots do not take refinement's factor";
    EXPECT_EQ(error(c, "s4p4"), ladderError("s4p4")) << "nor does a scale and plane-step step";
    EXPECT_EQ(error(c, "s1p1w"), 0.0);
    // Refinement with knots, nothing of its kind measured: the factors of its knobs alone, of which
    // only refinement's is measured.
    EXPECT_NEAR(error(c, "s4r8k"), 3 * ladderError("s4r8k"), 1e-9);
    // Its own kind measured: that, for both of its steps.
    c.observe(at("s4r8k"), 0.5 * ladderError("s4r8k"));
    EXPECT_NEAR(error(c, "s4r16k"), 0.5 * ladderError("s4r16k"), 1e-9);
    EXPECT_NEAR(error(c, "s4r8"), 3 * ladderError("s4r8"), 1e-9);
    EXPECT_EQ(error(c, "s2p1k"), ladderError("s2p1k")) << "knots at half size: no knob of its own measured";
    // The scale and plane-step steps scale each other, as on the plain ladder; knots at half size
    // then take the scale's factor (the knots' own is not measured alone).
    c.observe(at("s2p1"), 2 * ladderError("s2p1"));
    EXPECT_NEAR(error(c, "s4p4"), 2 * ladderError("s4p4"), 1e-9);
    EXPECT_NEAR(error(c, "s2p3"), 2 * ladderError("s2p3"), 1e-9);
    EXPECT_NEAR(error(c, "s2p1k"), 2 * ladderError("s2p1k"), 1e-9);
    // A lossy encoding's measured loss at one exact step is what the other one loses too.
    ErrorCalibration culledFirst = c;
    c.observe(0, 1.4);
    EXPECT_EQ(error(c, "s1p1w", true), 1.4);
    EXPECT_EQ(error(c, "s1p1w", false), 0.0);
    culledFirst.observe(at("s1p1w"), 1.3);
    EXPECT_EQ(culledFirst.errors(l, true).at(0), 1.3);
    EXPECT_EQ(culledFirst.errors(l, false).at(0), 0.0);
    // The ladder's errors are of raw pairs: in a lossy encoding no unmeasured step reports less
    // than the exact steps' measured loss.
    ErrorCalibration jpeg;
    jpeg.observe(0, 2.4);
    EXPECT_EQ(error(jpeg, "s4r16k", true), 2.4);
    EXPECT_EQ(error(jpeg, "s4p4", true), ladderError("s4p4"));
    EXPECT_EQ(error(jpeg, "s4r16k", false), ladderError("s4r16k"));
    for (int i = 0; i < ErrorCalibration::IDLE_SAMPLES_PER_KIND; ++i) {
        c.observe(at("s4r4"), ladderError("s4r4"));
    }
    EXPECT_NE(c.nextToMeasure(l), at("s2r4"));
    EXPECT_NE(c.nextToMeasure(l), at("s4r8")) << "s4r8 is the kind s4r4 measured";
    EXPECT_NE(c.nextToMeasure(l), at("s1p1w"));
}

// Within a refined kind the factor moves with the threshold: on one slab-scroll drag of the phantom
// (server/app-bench/README.md) s2r4 measured 2.58 times its ladder error and s4r48 1.51 times, and
// the steps between 2.2 to 1.5; one factor for the kind (the geometric mean of the measured ones)
// put s4r16 .. s4r48 34 to 48 % high. A refined step takes the factor interpolated between the
// measured steps on either side of it, and idle calibration measures both ends of each refined kind,
// the far end in its first round. (The ladder's refined steps now end at s4r16, and its refined knot
// steps run from s2r8k to s4r24k.)
TEST(ErrorCalibration, ARefinedStepTakesItsKindsFactorAlongTheThreshold) {
    const QualityLadder l = QualityLadder::builtIn("cpu");
    auto at = [&](const char* name) { return *l.find(*render::parseName(name)); };
    auto ladderError = [&](const char* name) {
        return l.steps()[static_cast<std::size_t>(at(name))].meanErrorCounts;
    };
    auto factor = [&](const ErrorCalibration& c, const char* name) {
        return c.errors(l).at(static_cast<std::size_t>(at(name))) / ladderError(name);
    };
    ErrorCalibration ends;
    ends.observe(at("s2r4"), 2.58 * ladderError("s2r4"));
    ends.observe(at("s4r16"), 1.51 * ladderError("s4r16"));
    double previous = 2.58;
    for (const char* between : {"s4r4", "s4r8"}) {
        const double f = factor(ends, between);
        EXPECT_LT(f, previous) << between;
        EXPECT_GT(f, 1.51) << between;
        previous = f;
    }
    // Log-linear in the ladder's error: s4r8 (0.360 on the ladder) between s2r4 (0.196) and
    // s4r16 (0.541).
    const double t = std::log(ladderError("s4r8") / ladderError("s2r4")) /
                     std::log(ladderError("s4r16") / ladderError("s2r4"));
    EXPECT_NEAR(factor(ends, "s4r8"), std::exp(std::log(2.58) + t * (std::log(1.51) - std::log(2.58))), 1e-9);
    EXPECT_GT(factor(ends, "s4r4"), std::sqrt(2.58 * 1.51)) << "near s2r4, above the kind's mean";
    EXPECT_LT(factor(ends, "s4r8"), std::sqrt(2.58 * 1.51)) << "nearer s4r16, below it";
    // Refinement with knots is a kind of its own: with none of it measured, the single knobs'
    // factors, as before (refinement's mean).
    EXPECT_NEAR(factor(ends, "s4r8k"), std::sqrt(2.58 * 1.51), 1e-9);
    // Within that kind too, the factor follows the threshold between its measured steps.
    ErrorCalibration knots;
    knots.observe(at("s2r8k"), 2.0 * ladderError("s2r8k"));
    knots.observe(at("s4r24k"), 1.2 * ladderError("s4r24k"));
    EXPECT_LT(factor(knots, "s4r14k"), 2.0);
    EXPECT_GT(factor(knots, "s4r14k"), 1.2);
    EXPECT_GT(factor(knots, "s4r8k"), factor(knots, "s4r16k"));
    // One measured step: the nearest, on either side.
    ErrorCalibration one;
    one.observe(at("s4r8"), 1.94 * ladderError("s4r8"));
    EXPECT_NEAR(factor(one, "s2r4"), 1.94, 1e-9);
    EXPECT_NEAR(factor(one, "s4r16"), 1.94, 1e-9);

    // The idle worker's order: each kind's most accurate step, then the far end of each refined kind.
    ErrorCalibration idle;
    std::vector<int> order;
    for (int i = 0; i < 100; ++i) {
        const auto next = idle.nextToMeasure(l);
        if (!next) {
            break;
        }
        order.push_back(*next);
        idle.observe(*next, l.steps()[static_cast<std::size_t>(*next)].meanErrorCounts);
    }
    ASSERT_FALSE(order.empty());
    EXPECT_EQ(order.front(), at("s2r4"));
    EXPECT_FALSE(idle.nextToMeasure(l)) << "every kind and far end measured";
    for (const char* measuredStep : {"s2r4", "s4r16", "s2r8k", "s4r24k", "s2p1", "s2p2", "s2p1k"}) {
        EXPECT_EQ(idle.samples(at(measuredStep)), ErrorCalibration::IDLE_SAMPLES_PER_KIND) << measuredStep;
    }
    for (const char* between : {"s1p1w", "s4r4", "s4r8", "s4r8k", "s4r14k", "s2p1w", "s4p4"}) {
        EXPECT_EQ(idle.samples(at(between)), 0) << between;
    }
    // In rounds: the seven (five kinds, two far ends) each once before any twice, in ladder order.
    ASSERT_GE(order.size(), 7u);
    const std::vector<int> round(order.begin(), order.begin() + 7);
    EXPECT_EQ(round, (std::vector<int>{at("s2r4"), at("s2r8k"), at("s4r16"), at("s4r24k"), at("s2p1"),
                                       at("s2p1k"), at("s2p2")}));
}

// A window that maps nearly every pixel to black or white hides the error (CT5N: 0.11 counts
// measured at a saturating window against 1.12 at the next drag's).
TEST(ErrorCalibration, AMeasurementAtASaturatingWindowDoesNotReplaceAGoodOne) {
    const QualityLadder l = threeSteps();
    ErrorCalibration c;
    c.observe(1, session::PairError{0.11, 0.05});  // 95 % of the pixels at 0 or 255
    EXPECT_FALSE(c.measured(1)) << "a first measurement that says nothing leaves the ladder's";
    EXPECT_EQ(c.saturated(1), 1);
    EXPECT_DOUBLE_EQ(c.errors(l)[1], 0.5);
    c.observe(1, session::PairError{1.12, 0.9});
    EXPECT_DOUBLE_EQ(*c.measured(1), 1.12);
    c.observe(1, session::PairError{0.11, 0.1});
    EXPECT_DOUBLE_EQ(*c.measured(1), 1.12) << "nor does it replace a good one";
    EXPECT_EQ(c.samples(1), 1);
    EXPECT_EQ(c.saturated(1), 2);
    // Past the threshold, a measurement counts by its unsaturated share against the estimate's:
    // 0.3 / (0.3 + 0.9) = 1/4 of the new estimate.
    c.observe(1, session::PairError{0.5, 0.3});
    EXPECT_NEAR(*c.measured(1), 0.75 * 1.12 + 0.25 * 0.5, 1e-12);
    // Alike windows: half and half, as before.
    ErrorCalibration alike;
    alike.observe(1, session::PairError{1.0, 0.6});
    alike.observe(1, session::PairError{3.0, 0.6});
    EXPECT_NEAR(*alike.measured(1), 2.0, 1e-12);
}

// The accurate step in a lossy interactive encoding (JPEG) is off by the encoding's loss.
TEST(ErrorCalibration, TheAccurateStepReportsALossyEncodingsLoss) {
    const QualityLadder l = threeSteps();
    ErrorCalibration c;
    EXPECT_EQ(c.errors(l, true)[0], 0) << "not measured yet";
    c.observe(0, 0.42);
    EXPECT_DOUBLE_EQ(*c.measured(0), 0.42);
    EXPECT_EQ(c.errors(l, false)[0], 0) << "a lossless encoding keeps the accurate step exact";
    EXPECT_DOUBLE_EQ(c.errors(l, true)[0], 0.42);
    // Step 0's measurement is no ratio to a ladder error: it scales nothing.
    EXPECT_DOUBLE_EQ(c.errors(l, true)[1], 0.5);
}

// A lossy encoding's own loss, measured on the pairs as they are encoded, stands until a final has
// measured a step: no JPEG step reports 0 counts for want of a final (LinkTest's first drag did).
TEST(ErrorCalibration, TheCodecsMeasuredLossIsTheLeastAnUnmeasuredStepReports) {
    const QualityLadder l = ladderOf({{1, 1, 0.0}, {2, 1, 0.5}, {4, 1, 1.0}});
    ErrorCalibration c;
    EXPECT_EQ(c.codecLossSamples(1), 0);
    EXPECT_FALSE(c.codecLoss(2).has_value());
    c.observeCodecLoss(1, 0.8);  // full size
    c.observeCodecLoss(2, 1.0);  // half size: more loss a shown pixel
    c.observeCodecLoss(2, 2.0);
    EXPECT_EQ(c.codecLossSamples(2), 2);
    EXPECT_DOUBLE_EQ(*c.codecLoss(2), 1.5);
    auto e = c.errors(l, true);
    EXPECT_DOUBLE_EQ(e[0], 0.8) << "the accurate step loses the codec's loss at full size";
    EXPECT_DOUBLE_EQ(e[1], 1.5) << "more than the ladder's raw 0.5: the codec's loss at its scale";
    EXPECT_DOUBLE_EQ(e[2], 1.0) << "no loss measured at scale 4: at least step 0's";
    EXPECT_EQ(c.errors(l, false)[1], 0.5) << "a lossless encoding reports the ladder's error";
    // A final's measurement of the shown pair (codec loss included) replaces the bound.
    c.observe(1, 1.2);
    c.observe(0, 0.6);
    e = c.errors(l, true);
    EXPECT_DOUBLE_EQ(e[0], 0.6);
    EXPECT_DOUBLE_EQ(e[1], 1.2);
    c.observeCodecLoss(0, 1.0);  // no such scale
    c.observeCodecLoss(1, std::nan(""));
    EXPECT_EQ(c.codecLossSamples(1), 1);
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
    c.observe(-1, 1.0);
    c.observe(1, -2.0);
    c.observe(1, std::numeric_limits<double>::quiet_NaN());
    c.observe(1, session::PairError{1.0, std::numeric_limits<double>::quiet_NaN()});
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
    EXPECT_NEAR(e->meanAbsCounts, 1.5, 1e-6);
    EXPECT_EQ(e->unsaturatedShare, 1.0);
    auto mono = session::shownPairError(interactive, accurate, true);
    ASSERT_TRUE(mono) << mono.error().message;
    EXPECT_NEAR(mono->meanAbsCounts, 3.0, 1e-6);
    payload::StereoPair empty;
    EXPECT_FALSE(session::shownPairError(empty, accurate, false));
}

TEST(ShownPairError, SaysHowMuchOfTheAccuratePairTheWindowLeftUnsaturated) {
    // Left eye: a quarter of its rows white, a quarter black; right eye: all grey.
    payload::GreyImage left = flat(64, 64, 100);
    std::fill(left.pixels.begin(), left.pixels.begin() + 16 * 64, 255);
    std::fill(left.pixels.end() - 16 * 64, left.pixels.end(), 0);
    payload::StereoPair accurate{left, flat(64, 64, 100)};
    payload::StereoPair interactive{accurate.left, accurate.right};
    auto both = session::shownPairError(interactive, accurate, false);
    ASSERT_TRUE(both);
    EXPECT_DOUBLE_EQ(both->unsaturatedShare, 0.75);
    auto mono = session::shownPairError(interactive, accurate, true);
    ASSERT_TRUE(mono);
    EXPECT_DOUBLE_EQ(mono->unsaturatedShare, 0.5);
    // 16 bits: white is 65535.
    payload::StereoPair sixteen{{2, 1, 16, {65535, 255}}, {2, 1, 16, {0, 1}}};
    auto s = session::shownPairError(sixteen, sixteen, false);
    ASSERT_TRUE(s);
    EXPECT_DOUBLE_EQ(s->unsaturatedShare, 0.5);
}
