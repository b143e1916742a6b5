// The CPU renderer's slice knots (RenderOptions::slicePlanes, render/cpu/SliceKnots.hpp) against the
// float64 reference and the renderer's own accurate render. For rays that do not drift between slices the
// knots are exact: mip and minip keep the z interpolation's extremes of every gap, mean the planes' weights
// per slice. So with (nearly) parallel rays every mode must match the reference to the renderers' one-count
// tolerance, at any phase of the planes against the slices, with a slab that runs past the volume,
// with falloff and at 16 bits. Where knots do not apply (mip with falloff) or save nothing (one plane
// a slice), the render is the accurate one bit for bit. Perspective and rotated views drift; there the
// test bounds the error on a smooth volume, and the cache never hands a knot projection to an
// accurate render. Every kernel target.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "CpuKernelTargetTest.hpp"
#include "RenderComparison.hpp"
#include "render/cpu/CpuRenderer.hpp"
#include "render/cpu/RayCastKernel.hpp"
#include "render/cpu/SliceKnots.hpp"

using namespace slabcast;
using namespace slabcast::rendertest;
using payload::GreyImage;

namespace {

// Knots whatever the rays' drift (RenderOptions::sliceKnotsMaxDriftVoxels infinite), so that the
// tests below see the knots' reconstruction in every view; KnotsStepAsideWhereTheRaysDriftTooFar
// tests the bound.
RenderOptions knots(bool cache = false) {
    RenderOptions o;
    o.useProjectionCache = cache;
    o.slicePlanes = true;
    o.sliceKnotsMaxDriftVoxels = std::numeric_limits<double>::infinity();
    return o;
}

// Mean absolute difference in 8-bit counts over both eyes.
double meanCounts(const StereoPair& a, const StereoPair& b) {
    double sum = 0;
    std::size_t n = 0;
    for (int e = 0; e < 2; ++e) {
        const GreyImage& x = e == 0 ? a.left : a.right;
        const GreyImage& y = e == 0 ? b.left : b.right;
        const double perCount = x.bits == 16 ? 257.0 : 1.0;
        for (std::size_t i = 0; i < std::min(x.pixels.size(), y.pixels.size()); ++i) {
            sum += std::abs(double(x.pixels[i]) - double(y.pixels[i])) / perCount;
            ++n;
        }
    }
    return n ? sum / double(n) : 0;
}

class SliceKnotsTest : public CpuKernelTargetTest {
  protected:
    void SetUp() override {
        mVolume = structuredVolume();
        startWith(mVolume);
    }

    // Against the float64 reference, as the conformance suite holds the accurate render.
    void expectWithinOneCount(const View& v, const std::string& what) {
        const StereoPair reference = renderReference(mVolume, v);
        const StereoPair knot = renderIt(v, knots());
        for (int e = 0; e < 2; ++e) {
            const Difference d =
                compare(e == 0 ? knot.left : knot.right, e == 0 ? reference.left : reference.right);
            EXPECT_LE(d.shareOverOne, MAX_SHARE_OVER_ONE_COUNT) << what << (e == 0 ? " left" : " right");
        }
    }

    std::shared_ptr<const volume::Volume> mVolume;
};

// A view whose rays are parallel to within 1e-5 of a voxel a gap: one eye (parallax 0) 1e7 mm away.
// (With parallax the eyes' rays are tilted, 1 degree by default: a ray that leaves the box through
// its side between two slices is then valid for part of a gap, which the knots see at the gap's
// ends only; DriftingRaysStayNearTheAccurateRender covers those.)
View parallelView(ProjectionMode mode) {
    View v = baseView();
    v.mode = mode;
    v.stereo.distanceMm = 1e7;
    v.stereo.parallaxDeg = 0;
    return v;
}

TEST_P(SliceKnotsTest, ParallelRaysMatchTheAccurateRenderInEveryMode) {
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
        // Phases of the planes against the slices (slices 2.5 mm apart, planes 2.5 / 3): centred on a
        // slice boundary, on a slice centre, and in between; and a slab that runs past the volume.
        for (double centre : {0.0, 1.25, 0.4, -3.1}) {
            for (double thickness : {20.0, 7.5, 60.0}) {
                View v = parallelView(mode);
                v.slab.centerMm = centre;
                v.slab.thicknessMm = thickness;
                expectWithinOneCount(v, std::string(proto::projectionModeName(mode)) + " centre " +
                                            std::to_string(centre) + " thickness " +
                                            std::to_string(thickness));
            }
        }
    }
}

TEST_P(SliceKnotsTest, MeanWithFalloffAndSixteenBits) {
    View v = parallelView(ProjectionMode::Mean);
    v.depthFalloffPerMm = 0.08;
    expectWithinOneCount(v, "mean falloff");
    v.depthFalloffPerMm = 0;
    v.image.bits = 16;
    expectWithinOneCount(v, "mean 16 bits");
    v.mode = ProjectionMode::Mip;
    expectWithinOneCount(v, "mip 16 bits");
}

TEST_P(SliceKnotsTest, WhereKnotsDoNotApplyTheRenderIsTheAccurateOne) {
    View falloff = parallelView(ProjectionMode::Mip);
    falloff.depthFalloffPerMm = 0.08;  // mip with falloff: per-plane display weights
    View onePerSlice = baseView();
    onePerSlice.slab.samplesPerSlice = 1;  // no more planes than slices: nothing to save
    View steep = parallelView(ProjectionMode::Mean);
    steep.depthFalloffPerMm = 1000;  // weights underflow across the slab: the per-ray relative weights
    for (const View& v : {falloff, onePerSlice, steep}) {
        const StereoPair accurate = renderIt(v, {.useProjectionCache = false});
        const StereoPair knot = renderIt(v, knots());
        EXPECT_EQ(knot.left.pixels, accurate.left.pixels);
        EXPECT_EQ(knot.right.pixels, accurate.right.pixels);
    }
}

// Perspective (the default 600 mm) and rotated views drift between slices: the knots are near, not
// exact. The bounds are twice what was measured (rotated mip: 4.2 counts, its noise's maxima fall
// between the knots); they guard the reconstruction (a gap's state across passes and box edges).
TEST_P(SliceKnotsTest, DriftingRaysStayNearTheAccurateRender) {
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
        for (bool rotated : {false, true}) {
            View v = baseView();
            v.mode = mode;
            v.stereo.parallaxDeg = 3;
            v.slab.thicknessMm = 40;
            if (rotated) {
                v.rotation = {20, 30};
            }
            const StereoPair accurate = renderIt(v, {.useProjectionCache = false});
            const StereoPair knot = renderIt(v, knots());
            // Measured here: straight 0.085 (mip), 0.006 (minip), 0.040 (mean); rotated 4.2, 0.18 and
            // 1.5. Rotated mip loses most: this volume's noise of +-40 HU a voxel (8.5 counts at its
            // 1200 HU window) has its maxima between the knots' crossings.
            const double bound = !rotated ? 0.5 : mode == ProjectionMode::Mip ? 8.0 : 3.0;
            EXPECT_LT(meanCounts(knot, accurate), bound)
                << proto::projectionModeName(mode) << (rotated ? " rotated" : " straight");
        }
    }
}

TEST_P(SliceKnotsTest, TheCacheNeverServesAKnotProjection) {
    View v = baseView();
    v.rotation = {20, 30};  // where knots differ from the accurate render
    const StereoPair accurate = renderIt(v, {.useProjectionCache = false});
    RenderStats stats;
    const StereoPair knotFirst = renderIt(v, knots(true), &stats);
    EXPECT_FALSE(stats.fromProjectionCache);
    EXPECT_NE(knotFirst.left.pixels, accurate.left.pixels) << "the view should show the knots' drift";
    // An accurate render after it casts (the knots filled no entry), then one from its entry.
    const StereoPair cast = renderIt(v, {}, &stats);
    EXPECT_FALSE(stats.fromProjectionCache);
    EXPECT_EQ(cast.left.pixels, accurate.left.pixels);
    renderIt(v, knots(true), &stats);
    EXPECT_FALSE(stats.fromProjectionCache);  // knots never read the cache
    const StereoPair cached = renderIt(v, {}, &stats);
    EXPECT_TRUE(stats.fromProjectionCache);
    EXPECT_EQ(cached.left.pixels, accurate.left.pixels);
}

// By default knots are cast only where the rays drift at most 1.3 voxels between slices: a rotated
// view (several voxels) gets the accurate render bit for bit, a straight one (the perspective's
// fraction of a voxel here) its knots.
TEST_P(SliceKnotsTest, KnotsStepAsideWhereTheRaysDriftTooFar) {
    View rotated = baseView();
    rotated.slab.thicknessMm = 40;
    rotated.rotation = {20, 30};
    View straight = rotated;
    straight.rotation = {0, 0};
    RenderOptions bounded = knots();
    bounded.sliceKnotsMaxDriftVoxels = RenderOptions{}.sliceKnotsMaxDriftVoxels;
    ASSERT_EQ(bounded.sliceKnotsMaxDriftVoxels, 1.3);

    const StereoPair accurate = renderIt(rotated, {.useProjectionCache = false});
    const StereoPair stepped = renderIt(rotated, bounded);
    EXPECT_EQ(stepped.left.pixels, accurate.left.pixels);
    EXPECT_EQ(stepped.right.pixels, accurate.right.pixels);
    EXPECT_NE(renderIt(rotated, knots()).left.pixels, accurate.left.pixels) << "unbounded knots drift";

    const StereoPair straightAccurate = renderIt(straight, {.useProjectionCache = false});
    const StereoPair straightKnots = renderIt(straight, bounded);
    EXPECT_NE(straightKnots.left.pixels, straightAccurate.left.pixels) << "a straight view keeps its knots";
    EXPECT_EQ(straightKnots.left.pixels, renderIt(straight, knots()).left.pixels);
}

// The drift measure itself: the corner rays' sideways run over one slice gap, in voxels.
TEST(SliceDrift, IsTheCornerRaysSidewaysRunOverOneGapInVoxels) {
    render::cpu::CastPlan p;
    p.width = p.height = 2;
    p.sx = 0.5;
    p.sy = 1.0;
    for (render::cpu::CastEye& e : p.eyes) {
        // Pixel (u, v)'s ray is (u + 0.5 - 1, v + 0.5 - 1, 10) * (1, 1, 1): corners at x, y = +-0.5.
        e.rayOrigin[0] = -1;
        e.rayOrigin[1] = -1;
        e.rayOrigin[2] = 10;
        e.stepU[0] = 1;
        e.stepV[1] = 1;
    }
    // Over a 2 mm gap a corner ray runs 0.5 / 10 * 2 = 0.1 mm sideways: 0.2 voxels of x, 0.1 of y.
    EXPECT_NEAR(render::cpu::sliceDriftVoxels(p, 2.0), 0.2, 1e-12);
    p.eyes[1].rayOrigin[2] = 0;  // rays parallel to the slices
    EXPECT_EQ(render::cpu::sliceDriftVoxels(p, 2.0), std::numeric_limits<double>::infinity());
    p.eyes[1].rayOrigin[2] = -10;
    p.eyes[1].stepV[2] = 15;  // rays running both ways in z (d.z -2.5 and 12.5)
    EXPECT_EQ(render::cpu::sliceDriftVoxels(p, 2.0), std::numeric_limits<double>::infinity());
}

TEST_P(SliceKnotsTest, OnePixelAndThousandsOfPlanes) {
    View v = parallelView(ProjectionMode::Mip);
    v.image.width = v.image.height = 1;
    expectWithinOneCount(v, "1x1");
    v = parallelView(ProjectionMode::Mean);
    v.slab.samplesPerSlice = 400;  // 3200 planes over 8 slices
    expectWithinOneCount(v, "400 samples a slice");
}

INSTANTIATE_TEST_SUITE_P(Targets, SliceKnotsTest, CPU_KERNEL_TARGETS, kernelTargetName);

}  // namespace
