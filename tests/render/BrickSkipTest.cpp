// The CPU renderer's brick skip (RenderOptions::brickSkip, render/cpu/CastPlan.hpp): mip and minip
// casts skip the planes whose samples cannot pass a ray's maximum (minimum) so far, bounded by
// per-tile voxel extremes (off by default: it costs more than it skips on the data at hand). It is
// exact and independent of the window, so with it on and off every
// view of the conformance suite (ConformanceViews.cpp, on its volumes) must give the same HU projection,
// float for float, and the same images, byte for byte, on every kernel target. It must also skip something
// where a ray has passed its maximum (else the equality would prove nothing), fill and re-window the
// projection cache as the plain cast does, leave the other modes without a skip, and follow
// SLABCAST_CPU_BRICK_SKIP.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "ConformanceViews.hpp"
#include "CpuKernelTargetTest.hpp"
#include "RenderComparison.hpp"
#include "render/cpu/CpuRenderer.hpp"

using namespace slabcast;
using namespace slabcast::rendertest;

namespace {

std::shared_ptr<const volume::Volume> structured() {
    return structuredForRun();
}

// The structured volume with bright (mip: +1500 HU) or dark (minip: -1500 HU) slices at both ends:
// a ray that has crossed one sees nothing past it that could pass it, so the skip skips (the
// structured volume alone, a sphere in noise, gives it too little: its bands stop testing).
std::shared_ptr<const volume::Volume> layered(ProjectionMode mode) {
    static const auto make = [](int hu) {
        auto v = std::make_shared<volume::Volume>(*structuredVolume());
        for (const int k : {0, 1, v->dims.z - 2, v->dims.z - 1}) {
            for (int j = 0; j < v->dims.y; ++j) {
                for (int i = 0; i < v->dims.x; ++i) {
                    v->hu[v->index(i, j, k)] = static_cast<int16_t>(hu);
                }
            }
        }
        return std::shared_ptr<const volume::Volume>(std::move(v));
    };
    static const auto bright = make(1500), dark = make(-1500);
    return mode == ProjectionMode::MinIp ? dark : bright;
}

using Case = ConformanceView;

// The same views in mip and minip (the suite's own cases are mostly mip), and refined renders.
void mirroredViews(const std::function<void(Case)>& add) {
    everyConformanceView([&](Case c) {
        if (c.view.mode == ProjectionMode::Mip && c.view.depthFalloffPerMm == 0.0) {
            c.view.mode = ProjectionMode::MinIp;
            c.name += " as minip";
            add(c);
        }
    });
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{10, 25}}) {
            View v = baseView();
            v.mode = mode;
            v.rotation = r;
            RenderOptions refined;
            refined.refineScale = 4;
            refined.refineCounts = 8;
            add({structured(), v, "refined " + rotationText(r), refined});
        }
    }
}

class BrickSkipTest : public CpuKernelTargetTest {
  protected:
    void SetUp() override { startWith(structured()); }

    struct Cast {
        std::vector<float> projection;
        StereoPair pair;
        RenderStats stats;
    };

    Cast cast(const Case& c, bool skip) {
        auto id = mRenderer->addVolume(c.volume);
        EXPECT_TRUE(id);
        RenderOptions o = c.options;
        o.useProjectionCache = false;
        o.brickSkip = skip;
        Cast out;
        auto pair = mRenderer->render(id ? *id : -1, c.view, o, &out.stats);
        EXPECT_TRUE(pair) << c.name << ": " << (pair ? "" : pair.error().message);
        const auto cast = mRenderer->lastCast();
        out.projection.assign(cast.begin(), cast.end());
        if (pair) {
            out.pair = std::move(pair).value();
        }
        return out;
    }

    // The case with the skip and without: the same floats and bytes. Returns the passes skipped.
    long long expectIdentical(const Case& c) {
        const Cast plain = cast(c, false);
        const Cast skipped = cast(c, true);
        EXPECT_EQ(plain.stats.passesSkipped, 0) << c.name << ": skipped with the skip off";
        // (Mip with falloff culls its accurate render by the window, with the skip or without.)
        EXPECT_EQ(skipped.stats.passesCulled, plain.stats.passesCulled) << c.name << ": the skip culled";
        EXPECT_EQ(plain.projection.size(), skipped.projection.size()) << c.name;
        EXPECT_TRUE(sameBits(plain.projection, skipped.projection)) << c.name << ": the projection differs";
        EXPECT_EQ(plain.pair.left.pixels, skipped.pair.left.pixels) << c.name << " left";
        EXPECT_EQ(plain.pair.right.pixels, skipped.pair.right.pixels) << c.name << " right";
        return skipped.stats.passesSkipped;
    }
};

// Each view of the structured volume is also cast on its layered copy (layered()), where the skip
// skips much: there it must have skipped something.
TEST_P(BrickSkipTest, EveryConformanceViewIsTheSameBitsWithAndWithoutTheSkip) {
    std::map<ProjectionMode, long long> skipped;
    int cases = 0;
    everyConformanceView([&](const Case& c) {
        expectIdentical(c);
        ++cases;
        if (c.volume == structured()) {
            Case layeredCase = c;
            layeredCase.volume = layered(c.view.mode);
            layeredCase.name += " (layered)";
            skipped[c.view.mode] += expectIdentical(layeredCase);
        }
    });
    EXPECT_GT(cases, 350);
    EXPECT_GT(skipped[ProjectionMode::Mip], 0) << "the skip skipped nothing in mip";
    EXPECT_EQ(skipped[ProjectionMode::Mean], 0) << "mean has no skip";
}

TEST_P(BrickSkipTest, TheSameViewsInMinipAndRefinedAreTheSameBitsToo) {
    std::map<ProjectionMode, long long> skipped;
    mirroredViews([&](const Case& c) {
        expectIdentical(c);
        if (c.volume == structured()) {
            Case layeredCase = c;
            layeredCase.volume = layered(c.view.mode);
            layeredCase.name += " (layered)";
            skipped[c.view.mode] += expectIdentical(layeredCase);
        }
    });
    EXPECT_GT(skipped[ProjectionMode::MinIp], 0) << "the skip skipped nothing in minip";
    EXPECT_GT(skipped[ProjectionMode::Mip], 0);
}

// The skip's projection is the plain one, so it fills the cache, and a window-only change re-maps it
// into the images the plain cast gives at that window.
TEST_P(BrickSkipTest, ItsProjectionIsCachedAndReWindowedAsThePlainOne) {
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp}) {
        auto id = mRenderer->addVolume(layered(mode));
        ASSERT_TRUE(id);
        mId = *id;
        View v = baseView();
        v.mode = mode;
        v.rotation = {10, 15};
        v.slab.thicknessMm = 30;  // the whole volume, its end slices too
        RenderStats stats;
        renderIt(v, {.brickSkip = true}, &stats);
        EXPECT_FALSE(stats.fromProjectionCache);
        EXPECT_GT(stats.passesSkipped, 0);
        for (View::Window w : {View::Window{-600, 1500}, View::Window{400, 1800}, View::Window{40, 80}}) {
            v.window = w;
            const StereoPair cached = renderIt(v, {.brickSkip = true}, &stats);
            EXPECT_TRUE(stats.fromProjectionCache);
            const StereoPair plain = renderIt(v, {.useProjectionCache = false, .brickSkip = false});
            EXPECT_EQ(cached.left.pixels, plain.left.pixels) << proto::projectionModeName(mode);
            EXPECT_EQ(cached.right.pixels, plain.right.pixels) << proto::projectionModeName(mode);
        }
    }
}

// With window culling asked as well, what is skipped counts as culled, and the images are the
// accurate ones (window culling's own test checks this at length).
TEST_P(BrickSkipTest, WithWindowCullingTheSkipsCountAsCulled) {
    View v = baseView();
    v.rotation = {20, 30};
    v.window = {40, 400};
    RenderStats stats;
    const StereoPair culled =
        renderIt(v, {.useProjectionCache = false, .windowCulled = true, .brickSkip = true}, &stats);
    EXPECT_GT(stats.passesCulled, 0);
    EXPECT_EQ(stats.passesSkipped, 0);
    EXPECT_GE(stats.passesTested, stats.passesCulled);
    const StereoPair plain = renderIt(v, {.useProjectionCache = false, .brickSkip = false});
    EXPECT_EQ(culled.left.pixels, plain.left.pixels);
    EXPECT_EQ(culled.right.pixels, plain.right.pixels);
}

// SLABCAST_CPU_BRICK_SKIP=0 keeps a renderer from skipping where a render asks for it, and =1 skips
// where a render does not ask; the images stay the same.
TEST_P(BrickSkipTest, TheEnvironmentTurnsItOffOrOnForAWholeRenderer) {
    View v = baseView();
    v.rotation = {10, 15};
    v.slab.thicknessMm = 30;
    auto here = mRenderer->addVolume(layered(ProjectionMode::Mip));
    ASSERT_TRUE(here);
    mId = *here;
    RenderStats stats;
    const StereoPair plain = renderIt(v, {.useProjectionCache = false}, &stats);
    EXPECT_EQ(stats.passesSkipped, 0) << "skipped without being asked";
    for (const char* setting : {"0", "1"}) {
        setenv("SLABCAST_CPU_BRICK_SKIP", setting, 1);
        render::cpu::CpuRenderer renderer(2);
        unsetenv("SLABCAST_CPU_BRICK_SKIP");
        auto id = renderer.addVolume(layered(ProjectionMode::Mip));
        ASSERT_TRUE(id);
        // Asked for where the environment says 0; not asked for where it says 1.
        const bool on = setting[0] == '1';
        auto pair = renderer.render(*id, v, {.useProjectionCache = false, .brickSkip = !on}, &stats);
        ASSERT_TRUE(pair);
        if (on) {
            EXPECT_GT(stats.passesSkipped, 0);
        } else {
            EXPECT_EQ(stats.passesSkipped, 0);
            EXPECT_EQ(stats.passesTested, 0);
        }
        EXPECT_EQ(pair->left.pixels, plain.left.pixels) << setting;
        EXPECT_EQ(pair->right.pixels, plain.right.pixels) << setting;
    }
}

// Every target this build and CPU have ("best" is AVX3 on a CPU with AVX-512; elsewhere "avx3"
// skips).
INSTANTIATE_TEST_SUITE_P(Targets, BrickSkipTest, ::testing::Values("best", "avx3", "avx2", "sse4", "scalar"),
                         kernelTargetName);

}  // namespace
