// LinkFit: interactive JPEG pairs sized to the link from their measured bytes. A link with room
// keeps the adaptive pick; a slow one lowers the quality first (the pair stays full size), then
// takes a larger scale; unmeasured qualities are predicted from measured ones.

#include <gtest/gtest.h>

#include "session/LinkFit.hpp"

namespace slabcast::session {
namespace {

constexpr int64_t FULL = 2 * 512 * 512;  // both eyes at 512 x 512

// The built-in ladder's step 0 at JPEG quality 85, with a full-size pair at 85 measured at 36 KB,
// fitted to a link of `bytesPerSecond` at 33 ms a pair.
LinkFit fitFullPickTo(double bytesPerSecond) {
    PairBytesModel m;
    m.observe(85, FULL, 36000);
    return fitToLink(QualityLadder::builtIn(), 0, 85, m, bytesPerSecond, 33, FULL);
}

TEST(PairBytesModel, PredictsFromWhatItMeasured) {
    PairBytesModel m;
    // Nothing measured: the prior (0.09 bytes a pixel at quality 85).
    EXPECT_NEAR(m.predict(85, FULL), 0.09 * FULL, 1);
    EXPECT_LT(m.predict(40, FULL), m.predict(85, FULL));
    m.observe(85, FULL, 36000);
    EXPECT_NEAR(m.predict(85, FULL), 36000, 1);
    EXPECT_NEAR(m.predict(85, FULL / 4), 9000, 1);
    // A lower quality, not measured: smaller by the size curve.
    const double q60 = m.predict(60, FULL);
    EXPECT_LT(q60, 36000);
    EXPECT_GT(q60, 10000);
    m.observe(60, FULL, 15000);
    EXPECT_NEAR(m.predict(60, FULL), 15000, 1);
}

TEST(LinkFit, ALinkWithRoomKeepsThePick) {
    // 20 Mbit/s: 2.5 MB/s x 33 ms x 0.8 = 66 KB a pair.
    const LinkFit fit = fitFullPickTo(2.5e6);
    EXPECT_FALSE(fit.limited);
    EXPECT_EQ(fit.step, 0);
    EXPECT_EQ(fit.jpegQuality, 85);
}

TEST(LinkFit, ASlowLinkLowersTheQualityFirst) {
    // 5 Mbit/s: 625 kB/s x 33 ms x 0.8 = 16.5 KB a pair.
    const LinkFit fit = fitFullPickTo(625e3);
    EXPECT_TRUE(fit.limited);
    EXPECT_EQ(fit.step, 0);  // still full size
    EXPECT_LT(fit.jpegQuality, 85);
    PairBytesModel m;
    m.observe(85, FULL, 36000);
    EXPECT_LE(m.predict(fit.jpegQuality, FULL), 0.8 * 625e3 * 0.033);
}

// Full size at 24 pairs/s before a smaller image at 30 (LINK_FULL_SIZE_FRAME_MS).
TEST(LinkFit, FullSizeAtTwentyFourPairsASecondBeforeASmallerImage) {
    const QualityLadder ladder = QualityLadder::builtIn();
    const auto scaleOf = [&](const LinkFit& fit) {
        return ladder.steps()[static_cast<std::size_t>(fit.step)].setting.scale;
    };
    PairBytesModel m;
    m.observe(85, FULL, 36000);
    m.observe(40, FULL, 19000);
    // 4.9 Mbit/s: 610 kB/s x 0.8 = 16.1 KB a pair at 33 ms, 20.3 KB at 41.7 ms.
    const LinkFit at24 = fitToLink(ladder, 0, 85, m, 610e3, 33, FULL);
    EXPECT_TRUE(at24.limited);
    EXPECT_EQ(at24.step, 0) << "19 KB fits 41.7 ms of 4.9 Mbit/s (20.3 KB): full size, slower";
    EXPECT_EQ(at24.jpegQuality, 40);
    // 4.5 Mbit/s: 14.8 KB at 33 ms, 18.7 KB at 41.7 ms; quality 35 is predicted at 17.4 KB.
    const LinkFit lower = fitToLink(ladder, 0, 85, m, 562e3, 33, FULL);
    EXPECT_EQ(lower.step, 0);
    EXPECT_EQ(lower.jpegQuality, 35);
    // Where even quality 30 at full size does not fit, a smaller image, at quality 40 or more.
    m.observe(35, FULL, 19000);
    m.observe(30, FULL, 19000);
    const LinkFit smaller = fitToLink(ladder, 0, 85, m, 562e3, 33, FULL);
    EXPECT_TRUE(smaller.limited);
    EXPECT_GT(scaleOf(smaller), 1) << "nothing at full size fits 18.7 KB: a smaller image";
    EXPECT_GE(smaller.jpegQuality, LINK_USUAL_MIN_QUALITY);
}

TEST(LinkFit, AVerySlowLinkTakesALargerScale) {
    // 1 Mbit/s: 3.3 KB a pair, less than the lowest quality at full size.
    const LinkFit fit = fitFullPickTo(125e3);
    EXPECT_TRUE(fit.limited);
    EXPECT_GT(QualityLadder::builtIn().steps()[static_cast<std::size_t>(fit.step)].setting.scale, 1);
}

TEST(LinkFit, ARefinedStepIsNotASmallerImage) {
    // The cpu ladder's refined steps render at a scale but send the full size.
    const QualityLadder ladder = QualityLadder::builtIn("cpu");
    PairBytesModel m;
    m.observe(85, FULL, 36000);
    for (int step = 0; step < static_cast<int>(ladder.steps().size()); ++step) {
        const LinkFit fit = fitToLink(ladder, step, 85, m, 125e3, 33, FULL);
        const render::QualitySetting& chosen = ladder.steps()[static_cast<std::size_t>(fit.step)].setting;
        if (fit.step != step) {
            EXPECT_FALSE(chosen.refines()) << "step " << step << " -> " << fit.step;
            EXPECT_GT(chosen.scale, 1);
        }
    }
}

TEST(PairBytesModel, PrefersAMeasurementOfTheSameSize) {
    PairBytesModel m;
    m.observe(85, FULL, 36000);
    m.observe(80, FULL / 16, 5000);  // a small image takes more a pixel
    EXPECT_NEAR(m.predict(80, FULL), 36000 * 1.0 / 1.2, 1);
}

TEST(LinkFit, NothingMeasuredFitsThePriorAndNoRateKeepsThePick) {
    const QualityLadder ladder = QualityLadder::builtIn();
    PairBytesModel m;
    // 2 Mbit/s, nothing measured yet: the prior's 47 KB at q85 does not fit 6.6 KB.
    const LinkFit first = fitToLink(ladder, 0, 85, m, 250e3, 33, FULL);
    EXPECT_TRUE(first.limited);
    EXPECT_GT(ladder.steps()[static_cast<std::size_t>(first.step)].setting.scale, 1);
    // 20 Mbit/s: it fits, the pick stays.
    EXPECT_FALSE(fitToLink(ladder, 0, 85, m, 2.5e6, 33, FULL).limited);
    m.observe(85, FULL, 36000);
    EXPECT_FALSE(fitToLink(ladder, 0, 85, m, 0, 33, FULL).limited);
    EXPECT_FALSE(fitToLink(ladder, -1, 85, m, 125e3, 33, FULL).limited);
}

}  // namespace
}  // namespace slabcast::session
