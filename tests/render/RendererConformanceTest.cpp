// Every renderer against the float64 reference, on small generated volumes: one suite, parameterised
// over one list of renderer factories (RENDERERS at the end). A new backend, or a variant of one,
// adds a line there, not a copy of these tests. A renderer that cannot start here is skipped with
// its error. GL-specific checks stay in GlRendererTest.cpp.
//
// Tolerance (RenderComparison.hpp): at least 99.9% of each eye's pixels within one count of the
// reference (at 16 bits, 257); the cache tests ask for the cached and the full cast to agree within
// one count everywhere.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <mutex>
#include <ostream>
#include <utility>

#include <nlohmann/json.hpp>

#include "ConformanceViews.hpp"
#include "GlTestRenderers.hpp"
#include "RenderComparison.hpp"
#include "TestVolumes.hpp"
#include "render/ReferenceRenderer.hpp"
#include "render/cpu/CpuRenderer.hpp"
#include "render/cpu/RayCastKernel.hpp"
#include "slabcast/proto/ViewCodec.hpp"

using namespace slabcast;
using namespace slabcast::rendertest;

namespace {

using MakeRenderer = std::function<proto::Result<std::unique_ptr<render::Renderer>>()>;

struct RendererCase {
    std::string label;
    MakeRenderer make;
    // For the CPU renderer: the kernel target forced for the test (cpu::forceKernelTarget, which is
    // process-wide: set in SetUp, back to "best" in TearDown); empty: the best.
    std::string kernelTarget;
    // An environment variable set for the test's renders (NAME=VALUE; unset in TearDown), e.g. the
    // CPU renderer's SLABCAST_CPU_SCRATCH=0; empty: none.
    std::string environment;
};

void PrintTo(const RendererCase& c, std::ostream* os) {
    *os << c.label;
}

template <class T>
proto::Result<std::unique_ptr<render::Renderer>> asRenderer(proto::Result<std::unique_ptr<T>> r) {
    if (!r) {
        return r.error();
    }
    return std::unique_ptr<render::Renderer>(std::move(*r));
}

MakeRenderer gl(const std::string& api, render::gl::VolumeFilter filter,
                render::gl::WindowStage window = render::gl::WindowStage::Auto) {
    return [=] { return asRenderer(makeGl(api, filter, window)); };
}

MakeRenderer cpu(int threads = 0) {
    return [=] {
        return proto::Result<std::unique_ptr<render::Renderer>>(
            std::make_unique<render::cpu::CpuRenderer>(threads));
    };
}

// The reference's pairs, kept for the whole run: every renderer case compares with the same ones.
// Keyed by the volume (held, so its address is never reused) and the view.
StereoPair referencePair(const std::shared_ptr<const volume::Volume>& vol, const View& v) {
    static std::mutex mutex;
    static std::map<std::pair<std::shared_ptr<const volume::Volume>, std::string>, StereoPair> cache;
    const auto key = std::make_pair(vol, proto::viewToJson(v).dump());
    std::lock_guard lock(mutex);
    auto it = cache.find(key);
    if (it == cache.end()) {
        it = cache.emplace(key, renderReference(vol, v)).first;
    }
    return it->second;
}

std::shared_ptr<const volume::Volume> structured() {
    return structuredForRun();
}

class RendererConformanceTest : public ::testing::TestWithParam<RendererCase> {
  protected:
    void SetUp() override {
        const RendererCase& c = GetParam();
        if (const auto eq = c.environment.find('='); eq != std::string::npos) {
            mEnvironment = c.environment.substr(0, eq);
            setenv(mEnvironment.c_str(), c.environment.substr(eq + 1).c_str(), 1);
        }
        if (!c.kernelTarget.empty()) {
            mForced = true;
            if (!render::cpu::forceKernelTarget(c.kernelTarget)) {
                GTEST_SKIP() << "kernel target " << c.kernelTarget
                             << " is not available on this CPU or in this build";
            }
        }
        auto r = c.make();
        if (!r) {
            GTEST_SKIP() << c.label << " cannot start here: " << r.error().message;
        }
        mRenderer = std::move(*r);
        if (mForced) {
            // The kernel runs on the forced target (Highway's names: "SSE4", "AVX2", "EMU128" or
            // "SCALAR" for the portable baseline), and the renderer says so.
            std::string target = render::cpu::kernelTarget();
            std::transform(target.begin(), target.end(), target.begin(), ::tolower);
            if (c.kernelTarget == "scalar") {
                EXPECT_TRUE(target == "emu128" || target == "scalar") << target;
            } else {
                EXPECT_EQ(target, c.kernelTarget);
            }
            EXPECT_NE(mRenderer->name().find(render::cpu::kernelTarget()), std::string::npos)
                << mRenderer->name();
        }
    }

    void TearDown() override {
        mRenderer.reset();
        if (!mEnvironment.empty()) {
            unsetenv(mEnvironment.c_str());
        }
        if (mForced) {
            EXPECT_TRUE(render::cpu::forceKernelTarget("best"));
        }
    }

    StereoPair renderIt(const std::shared_ptr<const volume::Volume>& vol, const View& v, RenderOptions o = {},
                        RenderStats* stats = nullptr) {
        auto id = mRenderer->addVolume(vol);
        EXPECT_TRUE(id) << (id ? "" : id.error().message);
        auto pair = mRenderer->render(id ? *id : -1, v, o, stats);
        EXPECT_TRUE(pair) << (pair ? "" : pair.error().message);
        return pair ? std::move(pair).value() : StereoPair{};
    }

    // Renders with both and checks the stated tolerance on both eyes.
    void expectMatches(const std::shared_ptr<const volume::Volume>& vol, const View& v,
                       const std::string& what, RenderOptions o = {}) {
        const StereoPair mine = renderIt(vol, v, o);
        const StereoPair ref = referencePair(vol, v);
        const int oneCount = v.image.bits == 16 ? 257 : 1;
        for (int e = 0; e < 2; ++e) {
            const Difference d = compare(e == 0 ? mine.left : mine.right, e == 0 ? ref.left : ref.right);
            EXPECT_LE(d.shareOverOne, MAX_SHARE_OVER_ONE_COUNT)
                << what << (e ? " right" : " left") << ": max " << d.maxCounts << " (one count = " << oneCount
                << ")";
        }
    }

    void expectAllMatch(ConformanceViewList views) {
        views([&](const ConformanceView& c) { expectMatches(c.volume, c.view, c.name, c.options); });
    }

    // The uniform volumes' views that `which(hu, bits)` picks, with the cache and without: every
    // sample is exactly hu, so every pixel must be the reference's value exactly.
    void expectUniformExact(const std::function<bool(int, int)>& which) {
        uniformVolumeViews([&](const ConformanceView& c) {
            const int hu = c.volume->hu[0], bits = c.view.image.bits;
            if (!which(hu, bits)) {
                return;
            }
            const int expected =
                proto::quantize(proto::displayValue(hu, c.view.window.level, c.view.window.width), bits);
            for (bool cache : {false, true}) {
                const StereoPair p = renderIt(c.volume, c.view, {.useProjectionCache = cache});
                ASSERT_EQ(p.left.pixels.size(), size_t(c.view.image.width) * size_t(c.view.image.height));
                for (auto px : p.left.pixels) {
                    ASSERT_EQ(px, expected) << c.name << " cache " << cache;
                }
            }
        });
    }

    std::unique_ptr<render::Renderer> mRenderer;
    bool mForced = false;
    std::string mEnvironment;
};

}  // namespace

// The views each of these tests matches are listed in ConformanceViews.cpp (BrickSkipTest casts them
// too), one list a test.
TEST_P(RendererConformanceTest, AllModesFalloffRotationBitsParallaxMatchReference) {
    expectAllMatch(allModesFalloffRotationBitsParallaxViews);
}

TEST_P(RendererConformanceTest, ZoomPanAndSlabPositionMatchReference) {
    expectAllMatch(zoomPanAndSlabPositionViews);
}

// Zoomed far out and far in, and panned partly and wholly off the volume, straight and rotated.
TEST_P(RendererConformanceTest, ExtremeZoomAndPanOffTheVolumeMatchReference) {
    expectAllMatch(extremeZoomAndPanOffTheVolumeViews);
}

TEST_P(RendererConformanceTest, SteepRotationsMatchReference) {
    expectAllMatch(steepRotationsViews);
}

// Rotation about x alone (the CPU kernel's row path) and about y alone or both (its general path).
TEST_P(RendererConformanceTest, RotationAboutXOnlyAndAboutYMatchReference) {
    expectAllMatch(rotationAboutXOnlyAndAboutYViews);
}

// Volumes one voxel wide, one row high or one slice deep: the edges are everywhere.
TEST_P(RendererConformanceTest, OneVoxelThickVolumesMatchReference) {
    expectAllMatch(oneVoxelThickVolumesViews);
}

// Image widths that are not a multiple of any SIMD width, and the one-pixel-wide image.
TEST_P(RendererConformanceTest, ImageWidthsNotAMultipleOfTheVectorMatchReference) {
    expectAllMatch(imageWidthsNotAMultipleOfTheVectorViews);
}

TEST_P(RendererConformanceTest, WindowOnlyChangeComesFromCacheAndEqualsFullCast) {
    const auto vol = structured();
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
        View v = baseView();
        v.mode = mode;
        v.rotation = {20, 30};
        v.depthFalloffPerMm = mode == ProjectionMode::Mip ? 0.0 : 0.05;
        RenderStats stats;
        renderIt(vol, v, {}, &stats);
        EXPECT_FALSE(stats.fromProjectionCache);
        for (View::Window w : {View::Window{-600, 1500}, View::Window{400, 1800}, View::Window{40, 80},
                               View::Window{0, 1e-3}}) {
            v.window = w;
            const StereoPair cached = renderIt(vol, v, {}, &stats);
            EXPECT_TRUE(stats.fromProjectionCache) << proto::projectionModeName(mode);
            EXPECT_EQ(stats.eyesCast, 2);
            const StereoPair full = renderIt(vol, v, {.useProjectionCache = false}, &stats);
            EXPECT_FALSE(stats.fromProjectionCache);
            // Same float HU either way, so identical but for a value on a rounding edge.
            EXPECT_LE(compare(cached.left, full.left).maxCounts, 1);
            EXPECT_LE(compare(cached.right, full.right).maxCounts, 1);
            EXPECT_LE(compare(cached.left, full.left).shareOverOne, 0.0);
        }
        // Anything but the window casts again.
        v.slab.centerMm += 1;
        renderIt(vol, v, {}, &stats);
        EXPECT_FALSE(stats.fromProjectionCache);
    }
}

TEST_P(RendererConformanceTest, WeightedMipNeverUsesTheCache) {
    const auto vol = structured();
    View v = baseView();
    v.depthFalloffPerMm = 0.1;
    RenderStats stats;
    renderIt(vol, v, {}, &stats);
    v.window.level += 100;
    renderIt(vol, v, {}, &stats);
    EXPECT_FALSE(stats.fromProjectionCache);
    expectMatches(vol, v, "weighted mip after a window change");
}

TEST_P(RendererConformanceTest, CacheKeepsSeveralViews) {
    const auto vol = structured();
    RenderStats stats;
    View a = baseView(), b = baseView();
    b.rotation.yDeg = 10;
    renderIt(vol, a, {}, &stats);
    renderIt(vol, b, {}, &stats);
    a.window.level = 200;
    renderIt(vol, a, {}, &stats);
    EXPECT_TRUE(stats.fromProjectionCache);
    b.window.width = 300;
    renderIt(vol, b, {}, &stats);
    EXPECT_TRUE(stats.fromProjectionCache);
    // Another image size is another entry.
    a.image.width = 33;
    renderIt(vol, a, {}, &stats);
    EXPECT_FALSE(stats.fromProjectionCache);
}

TEST_P(RendererConformanceTest, ZeroParallaxCastsOneEyeAndCopiesIt) {
    const auto vol = structured();
    View v = baseView();
    v.stereo.parallaxDeg = 0;
    v.rotation = {10, 10};
    for (bool cache : {false, true}) {
        RenderStats stats;
        const StereoPair p = renderIt(vol, v, {.useProjectionCache = cache}, &stats);
        EXPECT_EQ(stats.eyesCast, 1);
        EXPECT_EQ(p.left.pixels, p.right.pixels);
        if (cache) {
            // A window change windows the one cached eye, for both.
            View w = v;
            w.window = {300, 900};
            const StereoPair windowed = renderIt(vol, w, {}, &stats);
            EXPECT_TRUE(stats.fromProjectionCache);
            EXPECT_EQ(windowed.left.pixels, windowed.right.pixels);
            const StereoPair full = renderIt(vol, w, {.useProjectionCache = false}, &stats);
            EXPECT_LE(compare(windowed.left, full.left).maxCounts, 1);
        }
    }
    v.stereo.parallaxDeg = 2;
    RenderStats stats;
    const StereoPair p = renderIt(vol, v, {}, &stats);
    EXPECT_EQ(stats.eyesCast, 2);
    EXPECT_NE(p.left.pixels, p.right.pixels);
}

TEST_P(RendererConformanceTest, SameVolumeTwiceIsOneUpload) {
    const auto vol = structured();
    auto a = mRenderer->addVolume(vol);
    auto b = mRenderer->addVolume(vol);
    auto c = mRenderer->addVolume(structuredVolume());
    ASSERT_TRUE(a && b && c);
    EXPECT_EQ(*a, *b);
    EXPECT_NE(*a, *c);
}

TEST_P(RendererConformanceTest, RefusesANullVolumeAndAnUnknownId) {
    EXPECT_FALSE(mRenderer->addVolume(nullptr));
    auto pair = mRenderer->render(12345, baseView(), {});
    ASSERT_FALSE(pair);
    EXPECT_EQ(pair.error().code, proto::ErrorCode::UnknownVolume);
}

TEST_P(RendererConformanceTest, ExtremeValuesAndWindowsStayFinite) {
    expectAllMatch(extremeValuesAndWindowsViews);
}

TEST_P(RendererConformanceTest, TinyVolumesAndImages) {
    expectAllMatch(tinyVolumesAndImagesViews);
}

TEST_P(RendererConformanceTest, BigImageOfATinyVolume) {
    bigImageOfATinyVolumeViews([&](const ConformanceView& c) {
        RenderStats stats;
        const StereoPair mine = renderIt(c.volume, c.view, c.options, &stats);
        const int width = c.view.image.width, height = c.view.image.height;
        ASSERT_EQ(mine.left.pixels.size(), size_t(width) * size_t(height));
        // Every 64th pixel against the reference (the whole image would take the reference too long).
        const auto geometry = proto::stereoGeometry(c.view, c.volume->shape());
        ASSERT_TRUE(geometry);
        int worst = 0, overOne = 0, n = 0;
        for (int y = 13; y < height; y += 64) {
            for (int x = 29; x < width; x += 64, ++n) {
                const double g = render::ReferenceRenderer::pixelValue(*c.volume, *geometry, c.view,
                                                                       proto::Eye::Left, x, y);
                const int diff = std::abs(int(mine.left.at(x, y)) - proto::quantize(g, 8));
                worst = std::max(worst, diff);
                overOne += diff > 1 ? 1 : 0;
            }
        }
        EXPECT_LE(overOne, n / 1000) << "max " << worst;
        EXPECT_EQ(stats.eyesCast, 1);
    });
}

// round(255 g), not truncation: with W = 1000 around L = 0, hu = 1 gives 255 g = 127.755 (128, where
// truncation gives 127) and hu = -1 gives 127.245 (127); likewise at 16 bits. A uniform volume makes
// every sample exactly hu, so a renderer must equal the reference exactly here, through both paths.
TEST_P(RendererConformanceTest, RoundsToNearestLikeTheReference) {
    expectUniformExact([](int hu, int) { return std::abs(hu) <= 3; });
}

TEST_P(RendererConformanceTest, EmptySlabGivesBlack) {
    emptySlabViews([&](const ConformanceView& c) {
        RenderStats stats;
        const StereoPair p = renderIt(c.volume, c.view, c.options, &stats);
        EXPECT_EQ(stats.planesCast, 0) << c.name;
        for (auto px : p.left.pixels) {
            ASSERT_EQ(px, 0) << c.name;
        }
    });
}

using render::gl::VolumeFilter;
using render::gl::WindowStage;

// The renderers: one line each.
// ---- Numerical stability at the schema's extremes (server/render/STABILITY.md names these) --------

// Windows at the limits messages.json allows: widths of 1e-6 and 1e7 HU, levels of -1e5 and 1e5.
TEST_P(RendererConformanceTest, StabilityWindowsAtTheSchemaLimits) {
    expectAllMatch(stabilityWindowsAtTheSchemaLimitsViews);
}

// Depth falloff of 0, a gentle one and the schema's 1000/mm, with and without the cache.
TEST_P(RendererConformanceTest, StabilityFalloffFromZeroToTheSchemaMaximum) {
    expectAllMatch(stabilityFalloffViews);
}

// One plane, and 16384 (proto::MAX_SLAB_PLANES) planes all inside the box; one plane more is refused.
TEST_P(RendererConformanceTest, StabilityOnePlaneAndTheMostPlanes) {
    std::shared_ptr<const volume::Volume> tall;
    onePlaneAndTheMostPlanesViews([&](const ConformanceView& c) {
        tall = c.volume;
        RenderStats stats;
        renderIt(c.volume, c.view, c.options, &stats);
        EXPECT_EQ(stats.planesCast, c.view.slab.samplesPerSlice > 1 ? proto::MAX_SLAB_PLANES : 1) << c.name;
        expectMatches(c.volume, c.view, c.name, c.options);
    });
    auto id = mRenderer->addVolume(tall);
    ASSERT_TRUE(id);
    View over = baseView();
    over.slab.samplesPerSlice = 64;
    over.slab.thicknessMm = 128.01;  // 16386 planes
    auto refused = mRenderer->render(*id, over, {});
    ASSERT_FALSE(refused);
    EXPECT_EQ(refused.error().code, proto::ErrorCode::OutOfRange) << refused.error().message;
}

// Rays grazing the planes (a hair from 90 degrees) and parallel to them (exactly 90: no sample).
TEST_P(RendererConformanceTest, StabilityGrazingAndParallelRays) {
    expectAllMatch(stabilityGrazingAndParallelRaysViews);
}

// Zoom at the schema's limits: 1e-3 (the volume is a speck in the image) and 1e3 (a voxel fills it).
TEST_P(RendererConformanceTest, StabilityZoomAtTheSchemaLimits) {
    expectAllMatch(stabilityZoomAtTheSchemaLimitsViews);
}

// The eye almost on the slab's centre (0.001 mm) and 1e7 mm away, with parallax.
TEST_P(RendererConformanceTest, StabilityEyeDistanceAtTheSchemaLimits) {
    expectAllMatch(stabilityEyeDistanceViews);
}

// 16-bit output at the window's edges (L -+ W/2 = -+500 HU): a uniform volume at and beyond an edge
// gives exactly 0 or 65535, and one HU inside it the next counts (65.535 a HU), on every backend and
// through the cache.
TEST_P(RendererConformanceTest, StabilitySixteenBitsAtTheWindowEdges) {
    expectUniformExact([](int hu, int bits) { return std::abs(hu) >= 499 && bits == 16; });
}

INSTANTIATE_TEST_SUITE_P(
    Renderers, RendererConformanceTest,
    ::testing::Values(
        RendererCase{"gl_egl", gl("egl", VolumeFilter::Hardware), "", ""},
        RendererCase{"gl_osmesa", gl("osmesa", VolumeFilter::Hardware), "", ""},
        RendererCase{"gl_egl_manual_filter", gl("egl", VolumeFilter::Manual), "", ""},
        // What a GPU does: the window pass for fresh casts.
        RendererCase{"gl_egl_gpu_window_stage", gl("egl", VolumeFilter::Hardware, WindowStage::Gpu), "", ""},
        RendererCase{"cpu", cpu(), "", ""},  // every core, the best kernel target
        RendererCase{"cpu_1_thread", cpu(1), "", ""}, RendererCase{"cpu_avx2", cpu(), "avx2", ""},
        RendererCase{"cpu_sse4", cpu(), "sse4", ""}, RendererCase{"cpu_scalar", cpu(), "scalar", ""},
        // The general path without its footprint scratch: every sample from the volume.
        RendererCase{"cpu_no_footprint_scratch", cpu(), "", "SLABCAST_CPU_SCRATCH=0"}),
    [](const auto& p) { return p.param.label; });
