// The CPU renderer's adaptive refinement (RenderOptions::refineScale, refineCounts) against its own
// accurate render, on the kernel's targets: every pixel it casts (the coarse grid's, and those of
// cells whose grid samples spread over more than T display counts) equals the accurate render's
// bit for bit, an interpolated pixel lies within its cell's samples (one count of rounding either
// side), and T = 0 is the accurate render. Straight and rotated views (the kernel's two paths),
// both eyes, every mode, 8 and 16 bits, sizes the scale does not divide, 1x1 images.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "CpuKernelTargetTest.hpp"
#include "RenderComparison.hpp"
#include "TestVolumes.hpp"
#include "render/QualitySetting.hpp"
#include "render/cpu/CpuRenderer.hpp"
#include "render/cpu/RayCastKernel.hpp"

using namespace slabcast;
using namespace slabcast::rendertest;
using payload::GreyImage;

namespace {

// A volume with edges: a bright ball with a hard rim in a dark, noisy field, and a thin bright rod
// (the sort of feature that refinement must not lose where the grid sees it).
std::shared_ptr<const volume::Volume> edgeVolume() {
    static const auto vol = [] {
        auto v = testvol::randomVolume({40, 36, 16}, {0.8, 0.9, 2.0}, -30, 30, 11);
        for (int k = 0; k < v->dims.z; ++k) {
            for (int j = 0; j < v->dims.y; ++j) {
                for (int i = 0; i < v->dims.x; ++i) {
                    const double r = std::hypot(i - 19.5, j - 17.5, (k - 7.5) * 2.2);
                    int16_t add = r < 9 ? 700 : -900;
                    if (std::abs(i - 30) <= 0 && k > 3) {
                        add = 1200;
                    }
                    v->hu[v->index(i, j, k)] += add;
                }
            }
        }
        return v;
    }();
    return vol;
}

View viewOf(ProjectionMode mode, bool rotated, int width, int height) {
    View v = proto::View::defaults();
    v.image.width = width;
    v.image.height = height;
    v.window = {0, 1200};
    v.slab.thicknessMm = 20;
    v.slab.samplesPerSlice = 2;
    v.mode = mode;
    v.stereo.parallaxDeg = 3;
    if (rotated) {
        v.rotation = {20, 30};
    }
    return v;
}

struct Tally {
    long exact = 0;         // pixels that had to equal the accurate render
    long interpolated = 0;  // pixels that had to lie within their cell
};

class RefinedRenderTest : public CpuKernelTargetTest {
  protected:
    void SetUp() override { startWith(edgeVolume()); }

    // Checks the refined pair against the accurate one, pixel by pixel, and counts what it checked.
    Tally expectRefined(const View& v, int scale, int counts, const std::string& what) {
        const StereoPair accurate = renderIt(v, {.useProjectionCache = false});
        RenderStats stats;
        const StereoPair refined =
            renderIt(v, {.useProjectionCache = false, .refineScale = scale, .refineCounts = counts}, &stats);
        EXPECT_FALSE(stats.fromProjectionCache);
        Tally t;
        for (int e = 0; e < 2; ++e) {
            const GreyImage& a = e == 0 ? accurate.left : accurate.right;
            const GreyImage& r = e == 0 ? refined.left : refined.right;
            const std::string label = what + (e == 0 ? " left" : " right");
            EXPECT_EQ(r.width, v.image.width) << label;
            EXPECT_EQ(r.height, v.image.height) << label;
            if (r.pixels.size() != a.pixels.size() || a.pixels.empty()) {
                ADD_FAILURE() << label << ": sizes";
                continue;
            }
            checkEye(a, r, scale, counts, label, t);
        }
        return t;
    }

    void checkEye(const GreyImage& a, const GreyImage& r, int s, int counts, const std::string& label,
                  Tally& t) {
        const int w = a.width, h = a.height;
        const int cw = (w + s - 1) / s, ch = (h + s - 1) / s;
        const double perCount = a.bits == 16 ? 257.0 : 1.0;
        const auto at = [&](const GreyImage& img, int x, int y) {
            return static_cast<int>(img.pixels[static_cast<std::size_t>(y) * w + x]);
        };
        int failures = 0;
        for (int y = 0; y < h; ++y) {
            for (int x = 0; x < w; ++x) {
                const int i = x / s, j = y / s;
                const int i1 = std::min(i + 1, cw - 1), j1 = std::min(j + 1, ch - 1);
                const int c[4] = {at(a, s * i, s * j), at(a, s * i1, s * j), at(a, s * i, s * j1),
                                  at(a, s * i1, s * j1)};
                const int lo = *std::min_element(c, c + 4), hi = *std::max_element(c, c + 4);
                // The renderer decides on unrounded display values: a spread of T + 1 counts or more
                // after rounding is over T before it, one of T - 1 or less is at most T.
                const double spread = (hi - lo) / perCount;
                const bool sample = x % s == 0 && y % s == 0;
                const int mine = at(r, x, y), theirs = at(a, x, y);
                if (sample || spread > counts + 1) {
                    ++t.exact;
                    if (mine != theirs && ++failures <= 5) {
                        ADD_FAILURE()
                            << label << " (" << x << ", " << y << ")" << (sample ? " sample" : " cast")
                            << ": " << mine << " against the accurate " << theirs;
                    }
                } else if (spread < counts) {
                    ++t.interpolated;
                    const double slack = perCount;
                    if ((mine < lo - slack || mine > hi + slack) && ++failures <= 5) {
                        ADD_FAILURE() << label << " (" << x << ", " << y << ") interpolated: " << mine
                                      << " outside its cell's " << lo << " .. " << hi;
                    }
                }
            }
        }
        EXPECT_EQ(failures, 0) << label;
    }
};

TEST_P(RefinedRenderTest, CastPixelsAreExactAndTheRestLieWithinTheirCells) {
    Tally all;
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
        for (bool rotated : {false, true}) {
            for (int scale : {2, 4}) {
                for (int counts : {4, 16}) {
                    const View v = viewOf(mode, rotated, 64, 48);
                    const std::string what = std::string(proto::projectionModeName(mode)) +
                                             (rotated ? " rotated" : " straight") + " s" +
                                             std::to_string(scale) + "r" + std::to_string(counts);
                    const Tally t = expectRefined(v, scale, counts, what);
                    all.exact += t.exact;
                    all.interpolated += t.interpolated;
                }
            }
        }
    }
    // Both kinds were checked in earnest.
    EXPECT_GT(all.exact, 10000);
    EXPECT_GT(all.interpolated, 10000);
}

TEST_P(RefinedRenderTest, FalloffAndSixteenBits) {
    for (bool rotated : {false, true}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
            View v = viewOf(mode, rotated, 64, 48);
            v.depthFalloffPerMm = 0.08;  // mip: the kernel casts display values (WeightedMaxDisplay)
            expectRefined(v, 2, 8, std::string(proto::projectionModeName(mode)) + " falloff");
            v.depthFalloffPerMm = 0;
            v.image.bits = 16;
            expectRefined(v, 2, 8, std::string(proto::projectionModeName(mode)) + " 16 bits");
        }
    }
}

TEST_P(RefinedRenderTest, SizesTheScaleDoesNotDivideAndOnePixel) {
    for (bool rotated : {false, true}) {
        for (const auto& [w, h] : {std::pair{63, 47}, std::pair{65, 33}, std::pair{1, 1}, std::pair{1, 9},
                                   std::pair{7, 1}, std::pair{3, 3}}) {
            for (int scale : {2, 4}) {
                const View v = viewOf(ProjectionMode::Mip, rotated, w, h);
                expectRefined(v, scale, 8,
                              std::to_string(w) + "x" + std::to_string(h) + " s" + std::to_string(scale) +
                                  (rotated ? " rotated" : " straight"));
            }
        }
    }
}

TEST_P(RefinedRenderTest, ThresholdZeroIsTheAccurateRender) {
    for (bool rotated : {false, true}) {
        const View v = viewOf(ProjectionMode::Mip, rotated, 64, 48);
        const StereoPair accurate = renderIt(v, {.useProjectionCache = false});
        RenderStats stats;
        const StereoPair off =
            renderIt(v, {.useProjectionCache = false, .refineScale = 2, .refineCounts = 0}, &stats);
        EXPECT_EQ(off.left.pixels, accurate.left.pixels);
        EXPECT_EQ(off.right.pixels, accurate.right.pixels);
        EXPECT_EQ(stats.raysCast, 0);  // not a refined render
    }
}

// What a refined render casts: with a threshold no spread exceeds, the coarse grid alone; with a
// small one, more; never more than every pixel.
TEST_P(RefinedRenderTest, CastsTheGridAndOnlyTheCellsThatNeedIt) {
    const View v = viewOf(ProjectionMode::Mip, true, 64, 48);
    RenderStats flat, busy;
    renderIt(v, {.useProjectionCache = false, .refineScale = 4, .refineCounts = 255}, &flat);
    renderIt(v, {.useProjectionCache = false, .refineScale = 4, .refineCounts = 2}, &busy);
    EXPECT_EQ(flat.raysCast, 2LL * 16 * 12);
    EXPECT_GT(busy.raysCast, flat.raysCast);
    EXPECT_LT(busy.raysCast, 2LL * 64 * 48);
}

// A refined render is right for its window only: it neither fills nor reads the HU projection cache,
// so an accurate render after it, at another window, is still the accurate render.
TEST_P(RefinedRenderTest, BypassesTheProjectionCache) {
    View v = viewOf(ProjectionMode::Mip, false, 64, 48);
    RenderStats stats;
    renderIt(v, {.useProjectionCache = true});  // fills the cache
    renderIt(v, {.useProjectionCache = true, .refineScale = 2, .refineCounts = 8}, &stats);
    EXPECT_FALSE(stats.fromProjectionCache);
    v.window = {300, 500};
    renderIt(v, {.useProjectionCache = true, .refineScale = 2, .refineCounts = 8}, &stats);
    EXPECT_FALSE(stats.fromProjectionCache);
    const StereoPair cached = renderIt(v, {.useProjectionCache = true}, &stats);
    EXPECT_TRUE(stats.fromProjectionCache);  // the accurate entry of the first render, re-windowed
    const StereoPair cast = renderIt(v, {.useProjectionCache = false});
    EXPECT_EQ(cached.left.pixels, cast.left.pixels);
}

// The quality setting's names and what it applies: a refined setting keeps the view's size.
TEST(QualitySettingRefineTest, NamesAndOptions) {
    const render::QualitySetting s{2, 1, 8};
    EXPECT_EQ(render::name(s), "s2r8");
    EXPECT_EQ(render::name(render::QualitySetting{2, 2, 8}), "s2r8p2");
    EXPECT_EQ(render::name(render::QualitySetting{2, 1, 0}), "s2p1");
    View v = viewOf(ProjectionMode::Mip, false, 64, 48);
    EXPECT_EQ(render::applySetting(v, s).image.width, 64);
    EXPECT_EQ(render::applySetting(v, render::QualitySetting{2, 1, 0}).image.width, 32);
    const RenderOptions o = render::renderOptions(s);
    EXPECT_EQ(o.refineScale, 2);
    EXPECT_EQ(o.refineCounts, 8);
    EXPECT_FALSE(render::renderOptions(render::QualitySetting{2, 1, 0}).refines());
}

// parseName reads every name name() writes back into its setting, and nothing else.
TEST(QualitySettingRefineTest, ParseNameIsNamesInverse) {
    int named = 0;
    for (int scale : {1, 2, 4}) {
        for (int step = 1; step <= 8; ++step) {
            for (int counts : {0, 1, 8, 16, 255}) {
                for (bool knots : {false, true}) {
                    for (bool culled : {false, true}) {
                        const render::QualitySetting s{scale, step, counts, knots, culled};
                        if (counts > 0 && scale == 1) {
                            continue;  // not a refined setting: named as s1p{step}
                        }
                        const auto parsed = render::parseName(render::name(s));
                        ASSERT_TRUE(parsed) << render::name(s);
                        EXPECT_EQ(*parsed, s) << render::name(s);
                        ++named;
                    }
                }
            }
        }
    }
    EXPECT_EQ(named, (3 * 8 * 5 * 2 - 8 * 4 * 2) * 2);  // all but scale 1 with counts
    EXPECT_EQ(render::name(render::QualitySetting{1, 1, 0, false, true}), "s1p1w");
    EXPECT_EQ(render::name(render::QualitySetting{4, 1, 8, true, true}), "s4r8kw");
    for (const char* bad : {"",       "s",      "s3p1",  "s1",     "s2r",         "s2r0",    "s2r256",
                            "s1r8",   "s2p0",   "s2p9",  "s2r8p1", "s02p1",       "s2p1x",   "s2p1kk",
                            "s1p1wk", "s1p1ww", "s1p1W", "p1",     "s2p1-jpeg75", "s4r1000", "S2p1"}) {
        EXPECT_FALSE(render::parseName(bad)) << bad;
    }
}

INSTANTIATE_TEST_SUITE_P(Targets, RefinedRenderTest, CPU_KERNEL_TARGETS, kernelTargetName);

}  // namespace
