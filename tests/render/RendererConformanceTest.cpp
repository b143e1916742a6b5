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

// The structured volume, one instance for the run (so the reference pairs above are shared).
std::shared_ptr<const volume::Volume> structured() {
    static const auto vol = structuredVolume();
    return vol;
}

std::shared_ptr<const volume::Volume> randomVol(glm::ivec3 dims, glm::dvec3 spacing, uint32_t seed) {
    static std::map<std::tuple<int, int, int, uint32_t>, std::shared_ptr<const volume::Volume>> made;
    auto& v = made[{dims.x, dims.y, dims.z, seed}];
    if (!v) {
        v = testvol::randomVolume(dims, spacing, -1000, 1000, seed);
    }
    return v;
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

    std::unique_ptr<render::Renderer> mRenderer;
    bool mForced = false;
    std::string mEnvironment;
};

std::string rotationText(View::Rotation r) {
    return "rotation " + std::to_string(r.xDeg) + "," + std::to_string(r.yDeg);
}

}  // namespace

TEST_P(RendererConformanceTest, AllModesFalloffRotationBitsParallaxMatchReference) {
    const auto vol = structured();
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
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
                        expectMatches(vol, v,
                                      std::string(proto::projectionModeName(mode)) +
                                          " b=" + std::to_string(falloff) + " rot=" + std::to_string(rot) +
                                          " bits=" + std::to_string(bits) +
                                          " parallax=" + std::to_string(parallax),
                                      {.useProjectionCache = false});
                    }
                }
            }
        }
    }
}

TEST_P(RendererConformanceTest, ZoomPanAndSlabPositionMatchReference) {
    const auto vol = structured();
    struct Case {
        double zoom, panX, panY, centre, thickness;
    };
    for (const Case& c : {Case{2.5, 3, -2, 4, 7}, Case{0.4, -10, 5, -12, 40}, Case{1, 0, 0, 14, 5},
                          Case{7, 1.3, 0.7, 0, 2.5}}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
            View v = baseView();
            v.mode = mode;
            v.zoom = c.zoom;
            v.panMm = {c.panX, c.panY};
            v.slab.centerMm = c.centre;
            v.slab.thicknessMm = c.thickness;
            v.rotation = {-15, 40};
            v.stereo.parallaxDeg = 3;
            expectMatches(vol, v, "zoom " + std::to_string(c.zoom) + " centre " + std::to_string(c.centre));
        }
    }
}

// Zoomed far out and far in, and panned partly and wholly off the volume, straight and rotated.
TEST_P(RendererConformanceTest, ExtremeZoomAndPanOffTheVolumeMatchReference) {
    const auto vol = structured();
    struct Case {
        double zoom, panX, panY;
    };
    for (const Case& c : {Case{0.3, 0, 0}, Case{6, 0, 0}, Case{6, 9, -8}, Case{1, 15, -10}, Case{1, 400, 0},
                          Case{0.3, -1000, 1000}}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{25, -35}}) {
            View v = baseView();
            v.zoom = c.zoom;
            v.panMm = {c.panX, c.panY};
            v.rotation = r;
            v.stereo.parallaxDeg = 2;
            expectMatches(vol, v,
                          "zoom " + std::to_string(c.zoom) + " pan " + std::to_string(c.panX) + "," +
                              std::to_string(c.panY) + " " + rotationText(r));
        }
    }
}

TEST_P(RendererConformanceTest, SteepRotationsMatchReference) {
    const auto vol = structured();
    for (View::Rotation r : {View::Rotation{90, 0}, View::Rotation{0, 90}, View::Rotation{180, 0},
                             View::Rotation{135, -60}, View::Rotation{-89.9, 0.5}}) {
        View v = baseView();
        v.rotation = r;
        v.stereo.parallaxDeg = 1;
        v.slab.thicknessMm = 12;
        expectMatches(vol, v, rotationText(r));
    }
}

// Rotation about x alone keeps image rows along volume x (the CPU kernel's row path); rotation about
// y alone, or both, does not (its general path). Every mode, with and without falloff.
TEST_P(RendererConformanceTest, RotationAboutXOnlyAndAboutYMatchReference) {
    const auto vol = structured();
    for (View::Rotation r : {View::Rotation{15, 0}, View::Rotation{-35, 0}, View::Rotation{60, 0},
                             View::Rotation{0, 15}, View::Rotation{0, -35}, View::Rotation{0, 60}}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
            for (double falloff : {0.0, 0.05}) {
                View v = baseView();
                v.rotation = r;
                v.mode = mode;
                v.depthFalloffPerMm = falloff;
                v.stereo.parallaxDeg = 3;
                expectMatches(vol, v,
                              rotationText(r) + " " + std::string(proto::projectionModeName(mode)) +
                                  " b=" + std::to_string(falloff),
                              {.useProjectionCache = false});
            }
        }
    }
}

// Volumes one voxel wide, one row high or one slice deep: the edges are everywhere.
TEST_P(RendererConformanceTest, OneVoxelThickVolumesMatchReference) {
    for (glm::ivec3 dims : {glm::ivec3{1, 5, 4}, glm::ivec3{5, 1, 4}, glm::ivec3{5, 4, 1}}) {
        const auto vol = randomVol(dims, {1.5, 1.25, 2}, 11);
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
                expectMatches(vol, v,
                              std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                                  std::to_string(dims.z) + " " + rotationText(r) + " " +
                                  std::string(proto::projectionModeName(mode)));
            }
        }
    }
}

// Image widths that are not a multiple of any SIMD width, and the one-pixel-wide image.
TEST_P(RendererConformanceTest, ImageWidthsNotAMultipleOfTheVectorMatchReference) {
    const auto vol = structured();
    for (int width : {17, 33, 1}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{30, 0}, View::Rotation{20, 30}}) {
            View v = baseView();
            v.image.width = width;
            v.image.height = 13;
            v.rotation = r;
            v.stereo.parallaxDeg = 2;
            expectMatches(vol, v, "width " + std::to_string(width) + " " + rotationText(r));
        }
    }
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
    for (int16_t hu : {int16_t(-32768), int16_t(32767)}) {
        static std::map<int, std::shared_ptr<const volume::Volume>> volumes;  // shared by every case
        auto& vol = volumes[hu];
        if (!vol) {
            vol = testvol::uniformVolume({5, 4, 3}, {1, 1, 1}, hu);
        }
        for (View::Window w :
             {View::Window{0, 1e-6}, View::Window{0, 1e-3}, View::Window{0, 1e5}, View::Window{1e4, 100},
              View::Window{-1e4, 100}, View::Window{double(hu), 1e-6}}) {
            for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
                View v = baseView();
                v.image.width = 9;
                v.image.height = 7;
                v.window = w;
                v.mode = mode;
                v.stereo.parallaxDeg = 0;
                v.slab.thicknessMm = 2;
                expectMatches(vol, v,
                              "hu " + std::to_string(hu) + " window " + std::to_string(w.level) + "/" +
                                  std::to_string(w.width));
            }
        }
    }
}

TEST_P(RendererConformanceTest, TinyVolumesAndImages) {
    static const auto one = testvol::uniformVolume({1, 1, 1}, {0.5, 0.7, 3}, 300);
    View v = baseView();
    v.window = {0, 1000};
    expectMatches(one, v, "1x1x1 volume");
    v.image.width = 1;
    v.image.height = 1;
    v.stereo.parallaxDeg = 0;
    expectMatches(structured(), v, "1x1 image");
}

TEST_P(RendererConformanceTest, BigImageOfATinyVolume) {
    auto vol = testvol::blobVolume({4, 4, 2}, {1, 1, 1}, {1, 2, 0}, 0);
    View v = baseView();
    v.image.width = 4096;
    v.image.height = 4096;
    v.stereo.parallaxDeg = 0;
    v.window = {0, 2000};
    v.slab.thicknessMm = 2;
    RenderStats stats;
    const StereoPair mine = renderIt(vol, v, {}, &stats);
    ASSERT_EQ(mine.left.pixels.size(), 4096u * 4096u);
    // Every 64th pixel against the reference (the whole image would take the reference too long).
    const auto geometry = proto::stereoGeometry(v, vol->shape());
    ASSERT_TRUE(geometry);
    int worst = 0, overOne = 0, n = 0;
    for (int y = 13; y < 4096; y += 64) {
        for (int x = 29; x < 4096; x += 64, ++n) {
            const double g =
                render::ReferenceRenderer::pixelValue(*vol, *geometry, v, proto::Eye::Left, x, y);
            const int diff = std::abs(int(mine.left.at(x, y)) - proto::quantize(g, 8));
            worst = std::max(worst, diff);
            overOne += diff > 1 ? 1 : 0;
        }
    }
    EXPECT_LE(overOne, n / 1000) << "max " << worst;
    EXPECT_EQ(stats.eyesCast, 1);
}

// round(255 g), not truncation: with W = 1000 around L = 0, hu = 1 gives 255 g = 127.755 (128, where
// truncation gives 127) and hu = -1 gives 127.245 (127); likewise at 16 bits. A uniform volume makes
// every sample exactly hu, so a renderer must equal the reference exactly here, through both paths.
TEST_P(RendererConformanceTest, RoundsToNearestLikeTheReference) {
    for (int hu = -3; hu <= 3; ++hu) {
        auto vol = testvol::uniformVolume({6, 5, 4}, {1, 1, 1}, static_cast<int16_t>(hu));
        for (int bits : {8, 16}) {
            for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
                for (bool cache : {false, true}) {
                    View v = baseView();
                    v.image = {8, 6, bits};
                    v.window = {0, 1000};
                    v.mode = mode;
                    v.zoom = 2;  // every pixel inside the volume
                    v.stereo.parallaxDeg = 0;
                    v.slab.thicknessMm = 2;
                    const int expected = proto::quantize(proto::displayValue(hu, 0, 1000), bits);
                    const StereoPair p = renderIt(vol, v, {.useProjectionCache = cache});
                    for (auto px : p.left.pixels) {
                        ASSERT_EQ(px, expected) << "hu " << hu << " bits " << bits << " cache " << cache;
                    }
                }
            }
        }
    }
}

TEST_P(RendererConformanceTest, EmptySlabGivesBlack) {
    const auto vol = structured();
    View v = baseView();
    v.slab.centerMm = 500;  // no plane meets the box
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
        v.mode = mode;
        RenderStats stats;
        const StereoPair p = renderIt(vol, v, {}, &stats);
        EXPECT_EQ(stats.planesCast, 0);
        for (auto px : p.left.pixels) {
            ASSERT_EQ(px, 0);
        }
    }
}

using render::gl::VolumeFilter;
using render::gl::WindowStage;

// The renderers: one line each.
// ---- Numerical stability at the schema's extremes (server/render/STABILITY.md names these) --------

// Windows at the limits messages.json allows: widths of 1e-6 and 1e7 HU, levels of -1e5 and 1e5, on
// the structured volume (every mode; 8 and 16 bits).
TEST_P(RendererConformanceTest, StabilityWindowsAtTheSchemaLimits) {
    const auto vol = structured();
    for (View::Window w :
         {View::Window{0, 1e-6}, View::Window{-300, 1e-6}, View::Window{0, 1e7}, View::Window{-1e5, 1500},
          View::Window{1e5, 1500}, View::Window{-1e5, 1e7}, View::Window{1e5, 1e-6}}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
            for (int bits : {8, 16}) {
                View v = baseView();
                v.image = {24, 18, bits};
                v.window = w;
                v.mode = mode;
                v.rotation = {20, 30};
                expectMatches(vol, v,
                              std::string(proto::projectionModeName(mode)) + " window " +
                                  std::to_string(w.level) + "/" + std::to_string(w.width) + " bits " +
                                  std::to_string(bits));
            }
        }
    }
}

// Depth falloff of 0, a gentle one and the schema's 1000/mm (exp(-b t/N) underflows at once: a mip
// then shows nothing, a mean only its first valid plane), with and without the cache.
TEST_P(RendererConformanceTest, StabilityFalloffFromZeroToTheSchemaMaximum) {
    const auto vol = structured();
    for (double falloff : {0.0, 0.01, 1.0, 1000.0}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
            for (bool cache : {false, true}) {
                View v = baseView();
                v.image = {32, 24, 8};
                v.mode = mode;
                v.depthFalloffPerMm = falloff;
                v.rotation = {10, -15};
                expectMatches(vol, v,
                              std::string(proto::projectionModeName(mode)) + " falloff " +
                                  std::to_string(falloff) + (cache ? " cached" : ""),
                              {.useProjectionCache = cache});
            }
        }
    }
}

// One plane, and 16384 (proto::MAX_SLAB_PLANES) planes all inside the box: 64 a slice through 256
// slices, so a mean sums 16384 samples in float; one plane more is refused.
TEST_P(RendererConformanceTest, StabilityOnePlaneAndTheMostPlanes) {
    static const auto tall = randomVol({8, 6, 256}, {1.5, 2, 0.5}, 11);
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
        View v = baseView();
        v.image = {12, 10, 16};
        v.mode = mode;
        v.window = {0, 2000};
        v.stereo.parallaxDeg = 0;
        v.slab.samplesPerSlice = 64;
        v.slab.thicknessMm = 128;  // the whole volume: 128 mm * 64 / 0.5 mm = 16384 planes
        RenderStats stats;
        const StereoPair mine = renderIt(tall, v, {.useProjectionCache = false}, &stats);
        EXPECT_EQ(stats.planesCast, proto::MAX_SLAB_PLANES);
        const StereoPair ref = referencePair(tall, v);
        EXPECT_LE(compare(mine.left, ref.left).shareOverOne, MAX_SHARE_OVER_ONE_COUNT)
            << proto::projectionModeName(mode) << " 16384 planes: max "
            << compare(mine.left, ref.left).maxCounts;
        v.slab.samplesPerSlice = 0.01;
        v.slab.thicknessMm = 0.01;  // one plane
        renderIt(tall, v, {.useProjectionCache = false}, &stats);
        EXPECT_EQ(stats.planesCast, 1);
        expectMatches(tall, v, std::string(proto::projectionModeName(mode)) + " one plane");
    }
    auto id = mRenderer->addVolume(tall);
    ASSERT_TRUE(id);
    View over = baseView();
    over.slab.samplesPerSlice = 64;
    over.slab.thicknessMm = 128.01;  // 16386 planes
    auto refused = mRenderer->render(*id, over, {});
    ASSERT_FALSE(refused);
    EXPECT_EQ(refused.error().code, proto::ErrorCode::OutOfRange) << refused.error().message;
}

// Rays grazing the planes (rotations a hair from 90 degrees) and parallel to them (exactly 90: no
// sample, GEOMETRY.md), and the zero-parallax plane turned edge-on.
TEST_P(RendererConformanceTest, StabilityGrazingAndParallelRays) {
    const auto vol = structured();
    for (View::Rotation r : {View::Rotation{89.999, 0}, View::Rotation{0, 89.999}, View::Rotation{-89.99, 30},
                             View::Rotation{90, 0}, View::Rotation{0, -90}, View::Rotation{270, 90}}) {
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
            View v = baseView();
            v.image = {32, 24, 8};
            v.rotation = r;
            v.mode = mode;
            v.slab.thicknessMm = 20;
            expectMatches(vol, v, std::string(proto::projectionModeName(mode)) + " " + rotationText(r));
        }
    }
}

// Zoom at the schema's limits: 1e-3 (the volume is a speck in the image) and 1e3 (a voxel fills it).
TEST_P(RendererConformanceTest, StabilityZoomAtTheSchemaLimits) {
    const auto vol = structured();
    for (double zoom : {0.001, 1000.0}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{20, 30}}) {
            for (double panX : {0.0, 0.37}) {
                View v = baseView();
                v.image = {40, 30, 16};
                v.zoom = zoom;
                v.panMm = {panX, -0.21};
                v.rotation = r;
                expectMatches(
                    vol, v,
                    "zoom " + std::to_string(zoom) + " pan " + std::to_string(panX) + " " + rotationText(r));
            }
        }
    }
}

// The eye almost on the slab's centre (0.001 mm: most planes behind it) and 1e7 mm away (rays all
// but parallel to each other), with parallax.
TEST_P(RendererConformanceTest, StabilityEyeDistanceAtTheSchemaLimits) {
    const auto vol = structured();
    for (double distance : {0.001, 5.0, 1e7}) {
        for (View::Rotation r : {View::Rotation{0, 0}, View::Rotation{20, 30}}) {
            View v = baseView();
            v.image = {32, 24, 8};
            v.stereo.distanceMm = distance;
            v.stereo.parallaxDeg = 5;
            v.rotation = r;
            v.mode = ProjectionMode::Mean;
            expectMatches(vol, v, "distance " + std::to_string(distance) + " " + rotationText(r));
        }
    }
}

// 16-bit output at the window's edges (L -+ W/2 = -+500 HU): a uniform volume at and beyond an edge
// gives exactly 0 or 65535, and one HU inside it the next counts (65.535 a HU), on every backend and
// through the cache.
TEST_P(RendererConformanceTest, StabilitySixteenBitsAtTheWindowEdges) {
    for (int hu : {-501, -500, -499, 499, 500, 501}) {
        static std::map<int, std::shared_ptr<const volume::Volume>> volumes;
        auto& vol = volumes[hu];
        if (!vol) {
            vol = testvol::uniformVolume({6, 5, 4}, {1, 1, 1}, static_cast<int16_t>(hu));
        }
        for (bool cache : {false, true}) {
            for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
                View v = baseView();
                v.image = {8, 6, 16};
                v.window = {0, 1000};
                v.mode = mode;
                v.zoom = 2;  // every pixel inside the volume
                v.stereo.parallaxDeg = 0;
                v.slab.thicknessMm = 2;
                const int expected = proto::quantize(proto::displayValue(hu, 0, 1000), 16);
                const StereoPair p = renderIt(vol, v, {.useProjectionCache = cache});
                ASSERT_EQ(p.left.pixels.size(), 48u);
                for (auto px : p.left.pixels) {
                    ASSERT_EQ(px, expected)
                        << "hu " << hu << " cache " << cache << " " << proto::projectionModeName(mode);
                }
            }
        }
    }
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
