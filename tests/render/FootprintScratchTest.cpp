// The CPU renderer's footprint scratch (render/cpu/kernel/ChunkFootprint-inl.h, ChunkPath-inl.h): a
// rotated view's chunks read each plane from a float scratch of its z interpolation, built once for
// both eyes and, where planes lie between the same two slices, once for all of them; their vectors
// find their window of cells from their first and last lanes where the lanes are in order
// (RaySetup-inl.h's laneOrder) and skip the clamps where every crossing is inside the volume. None
// of that may change a bit: every view of the conformance suite, and views at about one voxel a
// pixel (where a vector's cells are widest), must give the same HU projection float for float, and
// the same images byte for byte, as the renderer that reads every sample straight from the volume
// (SLABCAST_CPU_SCRATCH=0), on every kernel target.
#include <gtest/gtest.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "ConformanceViews.hpp"
#include "CpuKernelTargetTest.hpp"
#include "RenderComparison.hpp"
#include "render/cpu/CpuRenderer.hpp"

using namespace slabcast;
using namespace slabcast::rendertest;

namespace {

struct Cast {
    std::vector<float> projection;
    StereoPair pair;
};

Cast castWith(render::cpu::CpuRenderer& renderer, const ConformanceView& c) {
    auto id = renderer.addVolume(c.volume);
    EXPECT_TRUE(id);
    RenderOptions o = c.options;
    o.useProjectionCache = false;
    Cast out;
    auto pair = renderer.render(id ? *id : -1, c.view, o);
    EXPECT_TRUE(pair) << c.name << ": " << (pair ? "" : pair.error().message);
    const auto cast = renderer.lastCast();
    out.projection.assign(cast.begin(), cast.end());
    if (pair) {
        out.pair = std::move(pair).value();
    }
    return out;
}

// Views whose rows cross about one voxel a pixel (a vector's 16 lanes span 16 voxels and more, so
// that its cells fill two vectors of a scratch row), with the lanes' crossings increasing and (past
// 90 degrees about y) decreasing along a vector, zoomed in until neighbouring lanes nearly share a
// cell, and with a wide parallax (each eye its own scratch).
void oneVoxelAPixelViews(const ConformanceViewSink& add) {
    const auto volume = randomForRun({96, 80, 40}, {1.0, 1.0, 1.5}, 7u);
    for (const View::Rotation r :
         {View::Rotation{20, 15}, View::Rotation{-25, 160}, View::Rotation{8, -40}, View::Rotation{35, 80}}) {
        for (const double zoom : {1.0, 1.3, 9.0}) {
            for (const ProjectionMode mode :
                 {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
                View v = baseView();
                v.image.width = 96;
                v.image.height = 72;
                v.rotation = r;
                v.zoom = zoom;
                v.mode = mode;
                v.slab.thicknessMm = 24;
                v.slab.samplesPerSlice = 3;
                v.window = {40, 400};
                add({volume,
                     v,
                     rotationText(r) + " zoom " + std::to_string(zoom) + " " +
                         std::string(proto::projectionModeName(mode)),
                     {}});
            }
        }
        View wide = baseView();
        wide.image.width = 96;
        wide.image.height = 72;
        wide.rotation = r;
        wide.stereo.parallaxDeg = 10;
        wide.slab.thicknessMm = 30;
        add({volume, wide, rotationText(r) + " parallax 10", {}});
    }
}

class FootprintScratchTest : public CpuKernelTargetTest {
  protected:
    void SetUp() override {
        startWith(structuredForRun());
        setenv("SLABCAST_CPU_SCRATCH", "0", 1);
        mDirect = std::make_unique<render::cpu::CpuRenderer>(2);
        unsetenv("SLABCAST_CPU_SCRATCH");
    }

    void expectIdentical(const ConformanceView& c) {
        const Cast scratch = castWith(*mRenderer, c);
        const Cast direct = castWith(*mDirect, c);
        EXPECT_TRUE(sameBits(scratch.projection, direct.projection)) << c.name << ": the projection differs";
        EXPECT_EQ(scratch.pair.left.pixels, direct.pair.left.pixels) << c.name << " left";
        EXPECT_EQ(scratch.pair.right.pixels, direct.pair.right.pixels) << c.name << " right";
    }

    std::unique_ptr<render::cpu::CpuRenderer> mDirect;
};

TEST_P(FootprintScratchTest, EveryConformanceViewIsTheSameBitsAsReadingTheVolume) {
    int cases = 0;
    everyConformanceView([&](const ConformanceView& c) {
        expectIdentical(c);
        ++cases;
    });
    EXPECT_GT(cases, 350);
}

TEST_P(FootprintScratchTest, ViewsAtOneVoxelAPixelAreTheSameBitsAsReadingTheVolume) {
    int cases = 0;
    oneVoxelAPixelViews([&](const ConformanceView& c) {
        expectIdentical(c);
        ++cases;
    });
    EXPECT_EQ(cases, 40);
}

INSTANTIATE_TEST_SUITE_P(Targets, FootprintScratchTest, CPU_KERNEL_TARGETS, kernelTargetName);

}  // namespace
