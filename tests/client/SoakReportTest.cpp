// When a soak's memory counts as a leak (SoakReport::slopeOk): a steady rise fails; an allocator step
// that is given back before the end bends the fitted slope but passes; a flat run passes.
#include <gtest/gtest.h>

#include "SoakRunner.hpp"

using slabcast::load::fitSlope;
using slabcast::load::RssSample;
using slabcast::load::SoakReport;

namespace {

// A 60 s soak with a 30 s warm-up and the sanitizer bound, its RSS sampled once a second.
SoakReport soakOf(double (*rssAt)(double)) {
    SoakReport r;
    r.durationS = 60;
    r.warmupS = 30;
    r.maxSlopeMbPerHour = 2000;
    for (int t = 0; t <= 60; ++t) {
        r.rss.push_back({static_cast<double>(t), rssAt(t)});
    }
    r.slopeMbPerHour = fitSlope(r.rss, r.warmupS) * 3600.0;
    r.rssAfterWarmupMb = rssAt(30);
    r.rssEndMb = rssAt(60);
    return r;
}

}  // namespace

TEST(SoakReport, ASteadyRiseIsALeak) {
    // 3.8 GB/h: a pair's 32 KB kept for each of 33 pairs a second.
    const SoakReport r = soakOf([](double t) { return 400 + t * 3800.0 / 3600.0; });
    EXPECT_GT(r.slopeMbPerHour, 2000);
    EXPECT_FALSE(r.slopeOk());
}

TEST(SoakReport, AStepThatIsGivenBackIsNot) {
    // Like the CI's ASan soak: 441 MB after the warm-up, climbing to 476 by 50 s, given back by the
    // end (421).
    const auto stepped = [](double t) { return t < 50 ? 441 + (t - 30) * 1.75 : t < 60 ? 476.0 : 421.0; };
    const SoakReport r = soakOf(stepped);
    EXPECT_GT(r.slopeMbPerHour, 2000);
    EXPECT_LT(r.rssEndMb, r.rssAfterWarmupMb);
    EXPECT_TRUE(r.slopeOk());
    // The same climb kept to the end is a rise of 35 MB in 30 s, over the bound's 16.7: a leak.
    const SoakReport kept = soakOf([](double t) { return t < 50 ? 441 + (t - 30) * 1.75 : 476.0; });
    EXPECT_FALSE(kept.slopeOk());
}

TEST(SoakReport, AFlatRunPasses) {
    const SoakReport r = soakOf([](double t) { return 300 + (static_cast<int>(t) % 3) * 0.3; });
    EXPECT_TRUE(r.slopeOk());
}
