// The CPU renderer's window culling (RenderOptions::windowCulled, render/cpu/CastPlan.hpp): mip and
// minip casts skip the planes whose samples the window cannot show, bounded by per-tile voxel
// extremes (render/cpu/TileExtremes.hpp). It is exact in display counts, so every culled pair must
// equal the accurate pair pixel for pixel: straight, rotated, parallel and close-eye views, zoomed
// and panned, slabs past the volume and of one slice, 8 and 16 bits, windows that hide much, little
// or nothing, and the schema's extreme windows; refined renders too. It must also skip something
// where the window hides air (else the equality would prove nothing), re-window a cached projection
// without ever filling the cache, and leave mean as it is. Mip with falloff (display values, never
// cached) culls its accurate render, exactly. Every kernel target.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "CpuKernelTargetTest.hpp"
#include "RenderComparison.hpp"
#include "render/cpu/CpuRenderer.hpp"
#include "render/cpu/RayCastKernel.hpp"

using namespace slabcast;
using namespace slabcast::rendertest;

namespace {

// A small chest: air around an elliptic body of soft tissue, two lungs with vessels, a spine, and
// noise everywhere (so that tile bounds are loose, as in CT).
std::shared_ptr<const volume::Volume> chestVolume() {
    auto v = testvol::uniformVolume({96, 80, 24}, {0.8, 0.8, 2.5}, -1000);
    uint32_t seed = 99;
    const auto noise = [&] {
        seed = seed * 1664525u + 1013904223u;
        return static_cast<int>((seed >> 8) % 41u) - 20;
    };
    for (int k = 0; k < v->dims.z; ++k) {
        for (int j = 0; j < v->dims.y; ++j) {
            for (int i = 0; i < v->dims.x; ++i) {
                const double x = i - 47.5, y = j - 39.5;
                int hu = -1000;
                if ((x / 40) * (x / 40) + (y / 30) * (y / 30) < 1) {
                    hu = 40;
                    for (const double cx : {-18.0, 18.0}) {
                        if (((x - cx) / 14) * ((x - cx) / 14) + (y / 20) * (y / 20) < 1) {
                            hu = std::hypot(x - cx - 3, y - 4 + k * 0.3) < 2 ? 60 : -850;
                        }
                    }
                    if (std::hypot(x, y - 22) < 5) {
                        hu = 1100;
                    }
                }
                v->hu[v->index(i, j, k)] = static_cast<int16_t>(hu + noise());
            }
        }
    }
    return v;
}

RenderOptions options(bool culled, bool cache = false) {
    RenderOptions o;
    o.useProjectionCache = cache;
    o.windowCulled = culled;
    return o;
}

View chestView(ProjectionMode mode) {
    View v = baseView();
    v.mode = mode;
    v.image.width = 96;
    v.image.height = 80;
    v.window = {40, 400};
    return v;
}

class WindowCullingTest : public CpuKernelTargetTest {
  protected:
    void SetUp() override { startWith(chestVolume()); }

    // The culled pair against the accurate one, pixel for pixel; returns the passes culled.
    long long expectEqual(const View& v, const std::string& what, RenderOptions accurate = options(false),
                          RenderOptions culled = options(true)) {
        const StereoPair want = renderIt(v, accurate);
        RenderStats stats;
        const StereoPair got = renderIt(v, culled, &stats);
        for (int e = 0; e < 2; ++e) {
            const auto& a = e == 0 ? got.left : got.right;
            const auto& b = e == 0 ? want.left : want.right;
            EXPECT_EQ(a.pixels, b.pixels) << what << (e == 0 ? " left" : " right") << ": max "
                                          << compare(a, b).maxCounts << " counts off";
        }
        return stats.passesCulled;
    }
};

struct Geometry {
    const char* name;
    void (*apply)(View&);
};
const Geometry GEOMETRIES[] = {
    {"straight", [](View&) {}},
    {"rotated",
     [](View& v) {
         v.rotation = {20, 30};
     }},
    {"rotated about x",
     [](View& v) {
         v.rotation = {35, 0};
     }},
    {"parallel",
     [](View& v) {
         v.stereo.distanceMm = 1e7;
         v.stereo.parallaxDeg = 0;
     }},
    {"close eye", [](View& v) { v.stereo.distanceMm = 40; }},
    {"eye in the slab", [](View& v) { v.stereo.distanceMm = 4; }},
    {"zoomed in, panned",
     [](View& v) {
         v.zoom = 3;
         v.panMm = {6, -4};
     }},
    {"zoomed out", [](View& v) { v.zoom = 0.3; }},
    {"slab past the volume",
     [](View& v) {
         v.slab.centerMm = 25;
         v.slab.thicknessMm = 60;
     }},
    {"one slice", [](View& v) { v.slab.thicknessMm = 2.5; }},
};

struct WindowCase {
    double level, width;
};
// Hiding air and lungs (mediastinum), air (bone), nothing (lung); all but the bone (a narrow
// high window), everything but air (a narrow low one); the schema's extremes.
const WindowCase WINDOWS[] = {{40, 400},   {400, 1800}, {-600, 1500}, {1000, 100},
                              {-900, 100}, {0, 1e-6},   {1e5, 10},    {-1e5, 1e7}};

TEST_P(WindowCullingTest, CulledPairsEqualTheAccuratePairsPixelForPixel) {
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp}) {
        for (const Geometry& g : GEOMETRIES) {
            for (const WindowCase& w : WINDOWS) {
                for (int bits : {8, 16}) {
                    View v = chestView(mode);
                    g.apply(v);
                    v.window = {w.level, w.width};
                    v.image.bits = bits;
                    expectEqual(v, std::string(proto::projectionModeName(mode)) + " " + g.name + " window " +
                                       std::to_string(w.level) + "/" + std::to_string(w.width) + " " +
                                       std::to_string(bits) + " bits");
                }
            }
        }
    }
}

TEST_P(WindowCullingTest, ItSkipsWhereTheWindowHidesAirAndOnlyWhenAsked) {
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp}) {
        for (const Geometry& g : {GEOMETRIES[0], GEOMETRIES[1]}) {
            View v = chestView(mode);
            g.apply(v);
            v.window = mode == ProjectionMode::Mip ? View::Window{40, 400} : View::Window{-900, 100};
            const std::string what = std::string(proto::projectionModeName(mode)) + " " + g.name;
            EXPECT_GT(expectEqual(v, what), 0) << what << ": nothing culled";
            RenderStats stats;
            renderIt(v, options(false), &stats);
            EXPECT_EQ(stats.passesCulled, 0) << what << ": culled without being asked";
        }
    }
}

TEST_P(WindowCullingTest, ModesItDoesNotApplyToRenderAsTheyWould) {
    View mean = chestView(ProjectionMode::Mean);
    EXPECT_EQ(expectEqual(mean, "mean"), 0);
    View falloff = chestView(ProjectionMode::Mean);
    falloff.depthFalloffPerMm = 0.05;
    EXPECT_EQ(expectEqual(falloff, "mean with falloff"), 0);
}

// Mip with falloff casts display values (w_n g(v_n)), which are never cached, so even its accurate
// render culls: a sample adds at most the pass's greatest weight times g of the tiles' bound. Against
// the same renderer with culling off (SLABCAST_CPU_CULL=0), pixel for pixel.
TEST_P(WindowCullingTest, MipWithFalloffCullsItsAccurateRenderExactly) {
    setenv("SLABCAST_CPU_CULL", "0", 1);
    render::cpu::CpuRenderer plain(2);
    unsetenv("SLABCAST_CPU_CULL");
    auto id = plain.addVolume(chestVolume());
    ASSERT_TRUE(id);
    long long culledAtMediastinum = 0;
    for (const Geometry& g : GEOMETRIES) {
        for (const WindowCase& w : WINDOWS) {
            for (double falloff : {0.02, 0.3, 1000.0}) {
                for (int bits : {8, 16}) {
                    View v = chestView(ProjectionMode::Mip);
                    g.apply(v);
                    v.window = {w.level, w.width};
                    v.depthFalloffPerMm = falloff;
                    v.image.bits = bits;
                    const std::string what = std::string(g.name) + " window " + std::to_string(w.level) +
                                             "/" + std::to_string(w.width) + " falloff " +
                                             std::to_string(falloff) + " " + std::to_string(bits) + " bits";
                    RenderStats stats;
                    auto want = plain.render(*id, v, options(false), &stats);
                    ASSERT_TRUE(want) << what;
                    EXPECT_EQ(stats.passesCulled, 0) << what;
                    const StereoPair got = renderIt(v, options(false), &stats);
                    EXPECT_EQ(got.left.pixels, want->left.pixels) << what << " left";
                    EXPECT_EQ(got.right.pixels, want->right.pixels) << what << " right";
                    if (w.level == 40 && w.width == 400 && falloff == 0.02) {
                        culledAtMediastinum += stats.passesCulled;
                    }
                }
            }
        }
    }
    EXPECT_GT(culledAtMediastinum, 0) << "mip with falloff culled nothing at the mediastinum window";
}

TEST_P(WindowCullingTest, RefinedRendersCullExactlyToo) {
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp}) {
        View v = chestView(mode);
        v.rotation = {10, 25};
        RenderOptions refined = options(false);
        refined.refineScale = 4;
        refined.refineCounts = 8;
        RenderOptions culled = refined;
        culled.windowCulled = true;
        expectEqual(v, "refined " + std::string(proto::projectionModeName(mode)), refined, culled);
    }
}

TEST_P(WindowCullingTest, ACulledCastReWindowsACachedProjectionButNeverFillsOne) {
    View v = chestView(ProjectionMode::Mip);
    v.window = {40, 400};
    RenderStats stats;
    renderIt(v, options(true, true), &stats);
    EXPECT_FALSE(stats.fromProjectionCache);
    // Had the culled cast filled the cache, this window change would re-map its (culled) HU.
    v.window = {-600, 1500};
    const StereoPair accurate = renderIt(v, options(false, true), &stats);
    EXPECT_FALSE(stats.fromProjectionCache) << "a culled cast filled the projection cache";
    // The accurate cast filled it: a culled render of another window re-maps it.
    v.window = {300, 800};
    const StereoPair culled = renderIt(v, options(true, true), &stats);
    EXPECT_TRUE(stats.fromProjectionCache) << "a culled render ignored the cached projection";
    EXPECT_EQ(stats.passesCulled, 0);
    EXPECT_EQ(culled.left.pixels, renderIt(v, options(false, false)).left.pixels);
    EXPECT_FALSE(accurate.left.pixels.empty());
}

INSTANTIATE_TEST_SUITE_P(Targets, WindowCullingTest, CPU_KERNEL_TARGETS, kernelTargetName);

}  // namespace
