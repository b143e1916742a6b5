// The CPU renderer's brick skip (RenderOptions::brickSkip, render/cpu/CastPlan.hpp): mip and minip
// casts skip the planes whose samples cannot pass a ray's maximum (minimum) so far, bounded by
// per-tile voxel extremes (off by default: it costs more than it skips on the data at hand). It is
// exact and independent of the window, so with it on and off every
// view of the conformance suite (RendererConformanceTest.cpp's views, listed again here, on its
// volumes) must give the same HU projection, float for float, and the same images, byte for byte,
// on every kernel target. It must also skip something where a ray has passed its maximum (else the
// equality would prove nothing), fill and re-window the projection cache as the plain cast does,
// leave the other modes without a skip, and follow SLABCAST_CPU_BRICK_SKIP.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "CpuKernelTargetTest.hpp"
#include "RenderComparison.hpp"
#include "render/cpu/CpuRenderer.hpp"

using namespace slabcast;
using namespace slabcast::rendertest;

namespace {

std::shared_ptr<const volume::Volume> structured() {
    static const auto vol = structuredVolume();
    return vol;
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

std::shared_ptr<const volume::Volume> randomVol(glm::ivec3 dims, glm::dvec3 spacing, uint32_t seed) {
    static std::map<std::tuple<int, int, int, uint32_t>, std::shared_ptr<const volume::Volume>> made;
    auto& v = made[{dims.x, dims.y, dims.z, seed}];
    if (!v) {
        v = testvol::randomVolume(dims, spacing, -1000, 1000, seed);
    }
    return v;
}

std::shared_ptr<const volume::Volume> uniform(glm::ivec3 dims, glm::dvec3 spacing, int hu) {
    static std::map<std::tuple<int, int, int, int>, std::shared_ptr<const volume::Volume>> made;
    auto& v = made[{dims.x, dims.y, dims.z, hu}];
    if (!v) {
        v = testvol::uniformVolume(dims, spacing, static_cast<int16_t>(hu));
    }
    return v;
}

// One view of the suite: its volume, the view and the options it renders with (the cache is
// always off here, so that both casts run; the cache has its own test below).
struct Case {
    std::shared_ptr<const volume::Volume> volume;
    View view;
    std::string name;
    RenderOptions options;
};

std::string rotationText(View::Rotation r) {
    return " rotation " + std::to_string(r.xDeg) + "," + std::to_string(r.yDeg);
}

// RendererConformanceTest's views, test by test, in its order.
void conformanceViews(const std::function<void(Case)>& add) {
    const auto vol = structured();
    const auto modeName = [](ProjectionMode m) { return std::string(proto::projectionModeName(m)); };
    constexpr ProjectionMode ALL_MODES[] = {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean};
    // AllModesFalloffRotationBitsParallaxMatchReference
    for (ProjectionMode mode : ALL_MODES) {
        for (double falloff : {0.0, 0.08}) {
            for (int rot = 0; rot < 2; ++rot) {
                for (int bits : {8, 16}) {
                    for (double parallax : {0.0, 10.0}) {
                        View v = baseView();
                        v.mode = mode;
                        v.depthFalloffPerMm = falloff;
                        v.rotation = rot ? View::Rotation{20, 30} : View::Rotation{0, 0};
                        v.image.bits = bits;
                        v.stereo.parallaxDeg = parallax;
                        add({vol,
                             v,
                             "all modes " + modeName(mode) + " b=" + std::to_string(falloff) +
                                 " rot=" + std::to_string(rot) + " bits=" + std::to_string(bits) +
                                 " parallax=" + std::to_string(parallax),
                             {}});
                    }
                }
            }
        }
    }
    // ZoomPanAndSlabPositionMatchReference
    struct Zoom {
        double zoom, panX, panY, centre, thickness;
    };
    for (const Zoom& c : {Zoom{2.5, 3, -2, 4, 7}, Zoom{0.4, -10, 5, -12, 40}, Zoom{1, 0, 0, 14, 5},
                          Zoom{7, 1.3, 0.7, 0, 2.5}}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
            View v = baseView();
            v.mode = mode;
            v.zoom = c.zoom;
            v.panMm = {c.panX, c.panY};
            v.slab.centerMm = c.centre;
            v.slab.thicknessMm = c.thickness;
            v.rotation = {-15, 40};
            v.stereo.parallaxDeg = 3;
            add({vol, v, "zoom " + std::to_string(c.zoom) + " centre " + std::to_string(c.centre), {}});
        }
    }
    // ExtremeZoomAndPanOffTheVolumeMatchReference
    struct Pan {
        double zoom, panX, panY;
    };
    for (const Pan& c : {Pan{0.3, 0, 0}, Pan{6, 0, 0}, Pan{6, 9, -8}, Pan{1, 15, -10}, Pan{1, 400, 0},
                         Pan{0.3, -1000, 1000}}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{25, -35}}) {
            View v = baseView();
            v.zoom = c.zoom;
            v.panMm = {c.panX, c.panY};
            v.rotation = r;
            v.stereo.parallaxDeg = 2;
            add({vol,
                 v,
                 "zoom " + std::to_string(c.zoom) + " pan " + std::to_string(c.panX) + "," +
                     std::to_string(c.panY) + rotationText(r),
                 {}});
        }
    }
    // SteepRotationsMatchReference
    for (View::Rotation r : {View::Rotation{90, 0}, View::Rotation{0, 90}, View::Rotation{180, 0},
                             View::Rotation{135, -60}, View::Rotation{-89.9, 0.5}}) {
        View v = baseView();
        v.rotation = r;
        v.stereo.parallaxDeg = 1;
        v.slab.thicknessMm = 12;
        add({vol, v, "steep" + rotationText(r), {}});
    }
    // RotationAboutXOnlyAndAboutYMatchReference
    for (View::Rotation r : {View::Rotation{15, 0}, View::Rotation{-35, 0}, View::Rotation{60, 0},
                             View::Rotation{0, 15}, View::Rotation{0, -35}, View::Rotation{0, 60}}) {
        for (ProjectionMode mode : ALL_MODES) {
            for (double falloff : {0.0, 0.05}) {
                View v = baseView();
                v.rotation = r;
                v.mode = mode;
                v.depthFalloffPerMm = falloff;
                v.stereo.parallaxDeg = 3;
                add({vol, v, "about one axis" + rotationText(r) + " " + modeName(mode), {}});
            }
        }
    }
    // OneVoxelThickVolumesMatchReference
    for (glm::ivec3 dims : {glm::ivec3{1, 5, 4}, glm::ivec3{5, 1, 4}, glm::ivec3{5, 4, 1}}) {
        const auto thin = randomVol(dims, {1.5, 1.25, 2}, 11);
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{30, 0}, View::Rotation{20, 30}}) {
            for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
                View v = baseView();
                v.image = {24, 20, 8};
                v.window = {0, 2000};
                v.mode = mode;
                v.rotation = r;
                v.zoom = 3;
                v.slab.thicknessMm = 6;
                v.stereo.parallaxDeg = 2;
                add({thin,
                     v,
                     std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" + std::to_string(dims.z) +
                         rotationText(r) + " " + modeName(mode),
                     {}});
            }
        }
    }
    // ImageWidthsNotAMultipleOfTheVectorMatchReference
    for (int width : {17, 33, 1}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{30, 0}, View::Rotation{20, 30}}) {
            View v = baseView();
            v.image.width = width;
            v.image.height = 13;
            v.rotation = r;
            v.stereo.parallaxDeg = 2;
            add({vol, v, "width " + std::to_string(width) + rotationText(r), {}});
        }
    }
    // WindowOnlyChangeComesFromCacheAndEqualsFullCast, its casts (the cache: CachedProjections below)
    for (ProjectionMode mode : ALL_MODES) {
        for (View::Window w : {View::Window{-600, 1500}, View::Window{400, 1800}, View::Window{40, 80},
                               View::Window{0, 1e-3}}) {
            View v = baseView();
            v.mode = mode;
            v.rotation = {20, 30};
            v.depthFalloffPerMm = mode == ProjectionMode::Mip ? 0.0 : 0.05;
            v.window = w;
            add({vol,
                 v,
                 "window " + std::to_string(w.level) + "/" + std::to_string(w.width) + " " + modeName(mode),
                 {}});
        }
    }
    // WeightedMipNeverUsesTheCache, CacheKeepsSeveralViews, ZeroParallaxCastsOneEyeAndCopiesIt
    {
        View v = baseView();
        v.depthFalloffPerMm = 0.05;
        add({vol, v, "weighted mip", {}});
        View b = baseView();
        b.rotation.yDeg = 10;
        add({vol, b, "rotated y 10", {}});
        View z = baseView();
        z.stereo.parallaxDeg = 0;
        z.rotation = {10, 10};
        for (ProjectionMode mode : ALL_MODES) {
            z.mode = mode;
            add({vol, z, "zero parallax " + modeName(mode), {}});
        }
    }
    // ExtremeValuesAndWindowsStayFinite
    for (int hu : {-32768, 32767}) {
        for (View::Window w :
             {View::Window{0, 1e-6}, View::Window{0, 1e-3}, View::Window{0, 1e5}, View::Window{1e4, 100},
              View::Window{-1e4, 100}, View::Window{double(hu), 1e-6}}) {
            for (ProjectionMode mode : ALL_MODES) {
                View v = baseView();
                v.image.width = 9;
                v.image.height = 7;
                v.window = w;
                v.mode = mode;
                v.stereo.parallaxDeg = 0;
                v.slab.thicknessMm = 2;
                add({uniform({5, 4, 3}, {1, 1, 1}, hu),
                     v,
                     "extreme hu " + std::to_string(hu) + " " + modeName(mode),
                     {}});
            }
        }
    }
    // TinyVolumesAndImages
    {
        View v = baseView();
        v.window = {0, 1000};
        add({uniform({1, 1, 1}, {0.5, 0.7, 3}, 300), v, "1x1x1 volume", {}});
        v.image.width = 1;
        v.image.height = 1;
        v.stereo.parallaxDeg = 0;
        add({vol, v, "1x1 image", {}});
    }
    // BigImageOfATinyVolume
    {
        View v = baseView();
        v.image.width = 4096;
        v.image.height = 4096;
        v.stereo.parallaxDeg = 0;
        v.window = {0, 2000};
        v.slab.thicknessMm = 2;
        add({testvol::blobVolume({4, 4, 2}, {1, 1, 1}, {1, 2, 0}, 0), v, "4096x4096 of a tiny volume", {}});
    }
    // RoundsToNearestLikeTheReference, StabilitySixteenBitsAtTheWindowEdges
    for (int hu : {-3, -2, -1, 0, 1, 2, 3, -501, -500, -499, 499, 500, 501}) {
        for (int bits : {8, 16}) {
            for (ProjectionMode mode : ALL_MODES) {
                View v = baseView();
                v.image = {8, 6, bits};
                v.window = {0, 1000};
                v.mode = mode;
                v.zoom = 2;
                v.stereo.parallaxDeg = 0;
                v.slab.thicknessMm = 2;
                add({uniform({6, 5, 4}, {1, 1, 1}, hu),
                     v,
                     "uniform " + std::to_string(hu) + " " + modeName(mode),
                     {}});
            }
        }
    }
    // EmptySlabGivesBlack
    for (ProjectionMode mode : ALL_MODES) {
        View v = baseView();
        v.slab.centerMm = 500;
        v.mode = mode;
        add({vol, v, "empty slab " + modeName(mode), {}});
    }
    // StabilityWindowsAtTheSchemaLimits
    for (View::Window w :
         {View::Window{0, 1e-6}, View::Window{-300, 1e-6}, View::Window{0, 1e7}, View::Window{-1e5, 1500},
          View::Window{1e5, 1500}, View::Window{-1e5, 1e7}, View::Window{1e5, 1e-6}}) {
        for (ProjectionMode mode : ALL_MODES) {
            for (int bits : {8, 16}) {
                View v = baseView();
                v.image = {24, 18, bits};
                v.window = w;
                v.mode = mode;
                v.rotation = {20, 30};
                add({vol, v, "schema window " + std::to_string(w.level) + "/" + std::to_string(w.width), {}});
            }
        }
    }
    // StabilityFalloffFromZeroToTheSchemaMaximum
    for (double falloff : {0.0, 0.01, 1.0, 1000.0}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
            View v = baseView();
            v.image = {32, 24, 8};
            v.mode = mode;
            v.depthFalloffPerMm = falloff;
            v.rotation = {10, -15};
            add({vol, v, "falloff " + std::to_string(falloff) + " " + modeName(mode), {}});
        }
    }
    // StabilityOnePlaneAndTheMostPlanes
    for (ProjectionMode mode : ALL_MODES) {
        const auto tall = randomVol({8, 6, 256}, {1.5, 2, 0.5}, 11);
        View v = baseView();
        v.image = {12, 10, 16};
        v.mode = mode;
        v.window = {0, 2000};
        v.stereo.parallaxDeg = 0;
        v.slab.samplesPerSlice = 64;
        v.slab.thicknessMm = 128;
        add({tall, v, "16384 planes " + modeName(mode), {}});
        v.slab.samplesPerSlice = 0.01;
        v.slab.thicknessMm = 0.01;
        add({tall, v, "one plane " + modeName(mode), {}});
    }
    // StabilityGrazingAndParallelRays
    for (View::Rotation r : {View::Rotation{89.999, 0}, View::Rotation{0, 89.999}, View::Rotation{-89.99, 30},
                             View::Rotation{90, 0}, View::Rotation{0, -90}, View::Rotation{270, 90}}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
            View v = baseView();
            v.image = {32, 24, 8};
            v.rotation = r;
            v.mode = mode;
            v.slab.thicknessMm = 20;
            add({vol, v, "grazing" + rotationText(r) + " " + modeName(mode), {}});
        }
    }
    // StabilityZoomAtTheSchemaLimits
    for (double zoom : {0.001, 1000.0}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{20, 30}}) {
            for (double panX : {0.0, 0.37}) {
                View v = baseView();
                v.image = {40, 30, 16};
                v.zoom = zoom;
                v.panMm = {panX, -0.21};
                v.rotation = r;
                add({vol, v, "schema zoom " + std::to_string(zoom) + rotationText(r), {}});
            }
        }
    }
    // StabilityEyeDistanceAtTheSchemaLimits (mean there; mip and minip here too, which the skip is for)
    for (double distance : {0.001, 5.0, 1e7}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{20, 30}}) {
            for (ProjectionMode mode : ALL_MODES) {
                View v = baseView();
                v.image = {32, 24, 8};
                v.stereo.distanceMm = distance;
                v.stereo.parallaxDeg = 5;
                v.rotation = r;
                v.mode = mode;
                add({vol,
                     v,
                     "distance " + std::to_string(distance) + rotationText(r) + " " + modeName(mode),
                     {}});
            }
        }
    }
}

// The same views in mip and minip (the suite's own cases are mostly mip), and refined renders.
void mirroredViews(const std::function<void(Case)>& add) {
    conformanceViews([&](Case c) {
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
            add({structured(), v, "refined" + rotationText(r), refined});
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
        // Bytes, not values: the same bits (a -0 for a 0, or another NaN, would differ here).
        // (An empty projection has no data() to compare: memcmp of null is undefined, and UBSan says so.)
        EXPECT_TRUE(
            plain.projection.size() == skipped.projection.size() &&
            (plain.projection.empty() || std::memcmp(plain.projection.data(), skipped.projection.data(),
                                                     plain.projection.size() * sizeof(float)) == 0))
            << c.name << ": the projection differs";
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
    conformanceViews([&](const Case& c) {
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
