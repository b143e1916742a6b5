// The GL renderer against the float64 reference, on small generated volumes, for both backends
// (EGL surfaceless and OSMesa; a backend that cannot start here is skipped with its error).
//
// Tolerance: GL evaluates the geometry in float32 and filters with the texture unit (float weights
// on llvmpipe) or the manual filter, so a display value can differ from the reference by a little and
// land on the other side of a rounding boundary (1 count). And a sample within float precision of a
// face of the box can be in for one renderer and out for the other; for a ray that grazes the box
// with one or two samples that can change the pixel by any amount (the accuracy bench finds one such
// pixel in ~500k at rotated views of thin volumes). So: at least 99.9% of pixels within one count
// (at 16 bits: within 257, one 8-bit count, the same physical accuracy), and no bound on the rare
// rest beyond that share.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <ostream>

#include "TestVolumes.hpp"
#include "render/ReferenceRenderer.hpp"
#include "render/RendererFactory.hpp"
#include "render/gl/EglContext.hpp"
#include "render/gl/GlProgram.hpp"
#include "render/gl/GlRenderer.hpp"
#include "render/gl/OsMesaContext.hpp"

using namespace slabcast;
using proto::ProjectionMode;
using proto::View;
using render::RenderOptions;
using render::RenderStats;
using render::StereoPair;

namespace {

struct Difference {
    int maxCounts = 0;
    double shareOverOne = 0;  // of pixels off by more than one (8-bit) count
};

Difference compare(const render::GreyImage& a, const render::GreyImage& b) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.pixels.size(), b.pixels.size());
    const int oneCount = a.bits == 16 ? 257 : 1;
    Difference d;
    std::size_t over = 0;
    for (std::size_t i = 0; i < std::min(a.pixels.size(), b.pixels.size()); ++i) {
        const int diff = std::abs(int(a.pixels[i]) - int(b.pixels[i]));
        d.maxCounts = std::max(d.maxCounts, diff);
        over += diff > oneCount ? 1 : 0;
    }
    d.shareOverOne = a.pixels.empty() ? 0 : double(over) / double(a.pixels.size());
    return d;
}

View baseView() {
    View v = View::defaults();
    v.image.width = 64;
    v.image.height = 48;
    v.window = {0, 1200};
    v.slab.thicknessMm = 20;
    v.slab.samplesPerSlice = 3;
    return v;
}

struct Backend {
    std::string api;  // egl or osmesa
    render::gl::VolumeFilter filter = render::gl::VolumeFilter::Auto;
    std::string label;
    render::gl::WindowStage window = render::gl::WindowStage::Auto;  // Host here (llvmpipe)
};

void PrintTo(const Backend& b, std::ostream* os) {
    *os << b.label;
}

std::unique_ptr<render::gl::GlRenderer> makeGl(const std::string& api, render::gl::VolumeFilter filter,
                                               render::gl::WindowStage window, std::string& why) {
    if (api == "egl") {
        auto ctx = render::gl::EglContext::create(render::gl::EglPlatform::Any);
        if (!ctx) {
            why = ctx.error().message;
            return nullptr;
        }
        auto r = render::gl::GlRenderer::create(std::move(*ctx), filter, window);
        if (!r) {
            why = r.error().message;
            return nullptr;
        }
        return std::move(*r);
    }
    auto ctx = render::gl::OsMesaContext::create();
    if (!ctx) {
        why = ctx.error().message;
        return nullptr;
    }
    auto r = render::gl::GlRenderer::create(std::move(*ctx), filter, window);
    if (!r) {
        why = r.error().message;
        return nullptr;
    }
    return std::move(*r);
}

class GlRendererTest : public ::testing::TestWithParam<Backend> {
  protected:
    void SetUp() override {
        std::string why;
        mGl = makeGl(GetParam().api, GetParam().filter, GetParam().window, why);
        if (!mGl) {
            GTEST_SKIP() << GetParam().api << " backend cannot start here: " << why;
        }
    }

    StereoPair renderGl(const std::shared_ptr<const volume::Volume>& vol, const View& v, RenderOptions o = {},
                        RenderStats* stats = nullptr) {
        auto id = mGl->addVolume(vol);
        EXPECT_TRUE(id) << (id ? "" : id.error().message);
        auto pair = mGl->render(id ? *id : -1, v, o, stats);
        EXPECT_TRUE(pair) << (pair ? "" : pair.error().message);
        return pair ? std::move(pair).value() : StereoPair{};
    }

    static StereoPair renderReference(const std::shared_ptr<const volume::Volume>& vol, const View& v) {
        render::ReferenceRenderer r(2);
        auto id = r.addVolume(vol);
        EXPECT_TRUE(id);
        auto pair = r.render(*id, v, {});
        EXPECT_TRUE(pair) << (pair ? "" : pair.error().message);
        return pair ? std::move(pair).value() : StereoPair{};
    }

    // Renders with both and checks the stated tolerance on both eyes.
    void expectMatches(const std::shared_ptr<const volume::Volume>& vol, const View& v,
                       const std::string& what, RenderOptions o = {}) {
        const StereoPair gl = renderGl(vol, v, o);
        const StereoPair ref = renderReference(vol, v);
        const int oneCount = v.image.bits == 16 ? 257 : 1;
        for (int e = 0; e < 2; ++e) {
            const Difference d = compare(e == 0 ? gl.left : gl.right, e == 0 ? ref.left : ref.right);
            EXPECT_LE(d.shareOverOne, 0.001) << what << (e ? " right" : " left") << ": max " << d.maxCounts
                                             << " (one count = " << oneCount << ")";
        }
    }

    std::unique_ptr<render::gl::GlRenderer> mGl;
};

std::shared_ptr<const volume::Volume> structuredVolume() {
    // Smooth structure plus noise: every sample position matters, as in CT.
    auto v = testvol::randomVolume({24, 20, 12}, {0.9, 1.1, 2.5}, -40, 40, 7);
    for (int k = 0; k < v->dims.z; ++k) {
        for (int j = 0; j < v->dims.y; ++j) {
            for (int i = 0; i < v->dims.x; ++i) {
                const double r = std::hypot(i - 11.5, j - 9.5, (k - 5.5) * 2.5);
                v->hu[v->index(i, j, k)] += static_cast<int16_t>(r < 6 ? 900 - 100 * r : -800 + 20 * r);
            }
        }
    }
    return v;
}

}  // namespace

TEST_P(GlRendererTest, NameSaysBackendAndRenderer) {
    EXPECT_EQ(mGl->name().rfind("gl-" + GetParam().api + " (", 0), 0u) << mGl->name();
    EXPECT_EQ(mGl->manualFilter(), GetParam().filter == render::gl::VolumeFilter::Manual);
    // Mesa's software rasterizers window fresh casts on the host unless told otherwise.
    EXPECT_EQ(mGl->hostWindow(), GetParam().window != render::gl::WindowStage::Gpu);
    EXPECT_NE(mGl->name().find(mGl->glRenderer()), std::string::npos);
}

TEST_P(GlRendererTest, AllModesFalloffRotationBitsParallaxMatchReference) {
    const auto vol = structuredVolume();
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

TEST_P(GlRendererTest, ZoomPanAndSlabPositionMatchReference) {
    const auto vol = structuredVolume();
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

TEST_P(GlRendererTest, SteepRotationsMatchReference) {
    const auto vol = structuredVolume();
    for (View::Rotation r : {View::Rotation{90, 0}, View::Rotation{0, 90}, View::Rotation{180, 0},
                             View::Rotation{135, -60}, View::Rotation{-89.9, 0.5}}) {
        View v = baseView();
        v.rotation = r;
        v.stereo.parallaxDeg = 1;
        v.slab.thicknessMm = 12;
        expectMatches(vol, v, "rotation " + std::to_string(r.xDeg) + "," + std::to_string(r.yDeg));
    }
}

TEST_P(GlRendererTest, WindowOnlyChangeComesFromCacheAndEqualsFullCast) {
    const auto vol = structuredVolume();
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
        View v = baseView();
        v.mode = mode;
        v.rotation = {20, 30};
        v.depthFalloffPerMm = mode == ProjectionMode::Mip ? 0.0 : 0.05;
        RenderStats stats;
        renderGl(vol, v, {}, &stats);
        EXPECT_FALSE(stats.fromProjectionCache);
        for (View::Window w : {View::Window{-600, 1500}, View::Window{400, 1800}, View::Window{40, 80},
                               View::Window{0, 1e-3}}) {
            v.window = w;
            const StereoPair cached = renderGl(vol, v, {}, &stats);
            EXPECT_TRUE(stats.fromProjectionCache) << proto::projectionModeName(mode);
            EXPECT_EQ(stats.eyesCast, 2);
            const StereoPair full = renderGl(vol, v, {.useProjectionCache = false}, &stats);
            EXPECT_FALSE(stats.fromProjectionCache);
            // Same float HU either way, so identical but for a value on a rounding edge.
            EXPECT_LE(compare(cached.left, full.left).maxCounts, 1);
            EXPECT_LE(compare(cached.right, full.right).maxCounts, 1);
            EXPECT_LE(compare(cached.left, full.left).shareOverOne, 0.0);
        }
        // Anything but the window casts again.
        v.slab.centerMm += 1;
        renderGl(vol, v, {}, &stats);
        EXPECT_FALSE(stats.fromProjectionCache);
    }
}

TEST_P(GlRendererTest, WeightedMipNeverUsesTheCache) {
    const auto vol = structuredVolume();
    View v = baseView();
    v.depthFalloffPerMm = 0.1;
    RenderStats stats;
    renderGl(vol, v, {}, &stats);
    v.window.level += 100;
    renderGl(vol, v, {}, &stats);
    EXPECT_FALSE(stats.fromProjectionCache);
    expectMatches(vol, v, "weighted mip after a window change");
}

TEST_P(GlRendererTest, CacheKeepsSeveralViews) {
    const auto vol = structuredVolume();
    RenderStats stats;
    View a = baseView(), b = baseView();
    b.rotation.yDeg = 10;
    renderGl(vol, a, {}, &stats);
    renderGl(vol, b, {}, &stats);
    a.window.level = 200;
    renderGl(vol, a, {}, &stats);
    EXPECT_TRUE(stats.fromProjectionCache);
    b.window.width = 300;
    renderGl(vol, b, {}, &stats);
    EXPECT_TRUE(stats.fromProjectionCache);
    // Another image size is another entry.
    a.image.width = 33;
    renderGl(vol, a, {}, &stats);
    EXPECT_FALSE(stats.fromProjectionCache);
}

TEST_P(GlRendererTest, ZeroParallaxCastsOneEyeAndCopiesIt) {
    const auto vol = structuredVolume();
    View v = baseView();
    v.stereo.parallaxDeg = 0;
    v.rotation = {10, 10};
    for (bool cache : {false, true}) {
        RenderStats stats;
        const StereoPair p = renderGl(vol, v, {.useProjectionCache = cache}, &stats);
        EXPECT_EQ(stats.eyesCast, 1);
        EXPECT_EQ(p.left.pixels, p.right.pixels);
        if (cache) {
            // A window change windows the one cached eye on the host, for both.
            View w = v;
            w.window = {300, 900};
            const StereoPair windowed = renderGl(vol, w, {}, &stats);
            EXPECT_TRUE(stats.fromProjectionCache);
            EXPECT_EQ(windowed.left.pixels, windowed.right.pixels);
            const StereoPair full = renderGl(vol, w, {.useProjectionCache = false}, &stats);
            EXPECT_LE(compare(windowed.left, full.left).maxCounts, 1);
        }
    }
    v.stereo.parallaxDeg = 2;
    RenderStats stats;
    const StereoPair p = renderGl(vol, v, {}, &stats);
    EXPECT_EQ(stats.eyesCast, 2);
    EXPECT_NE(p.left.pixels, p.right.pixels);
}

TEST_P(GlRendererTest, SameVolumeTwiceIsOneUpload) {
    const auto vol = structuredVolume();
    auto a = mGl->addVolume(vol);
    auto b = mGl->addVolume(vol);
    auto c = mGl->addVolume(structuredVolume());
    ASSERT_TRUE(a && b && c);
    EXPECT_EQ(*a, *b);
    EXPECT_NE(*a, *c);
}

TEST_P(GlRendererTest, RefusesWhatItCannotDo) {
    auto tooWide = testvol::uniformVolume({mGl->max3dTextureSize() + 1, 1, 1}, {1, 1, 1}, 0);
    auto id = mGl->addVolume(tooWide);
    ASSERT_FALSE(id);
    EXPECT_NE(id.error().message.find("GL_MAX_3D_TEXTURE_SIZE"), std::string::npos) << id.error().message;
    EXPECT_FALSE(mGl->addVolume(nullptr));
    auto pair = mGl->render(12345, baseView(), {});
    ASSERT_FALSE(pair);
    EXPECT_EQ(pair.error().code, proto::ErrorCode::UnknownVolume);
}

TEST_P(GlRendererTest, ExtremeValuesAndWindowsStayFinite) {
    for (int16_t hu : {int16_t(-32768), int16_t(32767)}) {
        auto vol = testvol::uniformVolume({5, 4, 3}, {1, 1, 1}, hu);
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

TEST_P(GlRendererTest, TinyVolumesAndImages) {
    auto one = testvol::uniformVolume({1, 1, 1}, {0.5, 0.7, 3}, 300);
    View v = baseView();
    v.window = {0, 1000};
    expectMatches(one, v, "1x1x1 volume");
    v.image.width = 1;
    v.image.height = 1;
    v.stereo.parallaxDeg = 0;
    expectMatches(structuredVolume(), v, "1x1 image");
}

TEST_P(GlRendererTest, BigImageOfATinyVolume) {
    auto vol = testvol::blobVolume({4, 4, 2}, {1, 1, 1}, {1, 2, 0}, 0);
    View v = baseView();
    v.image.width = 4096;
    v.image.height = 4096;
    v.stereo.parallaxDeg = 0;
    v.window = {0, 2000};
    v.slab.thicknessMm = 2;
    RenderStats stats;
    const StereoPair gl = renderGl(vol, v, {}, &stats);
    ASSERT_EQ(gl.left.pixels.size(), 4096u * 4096u);
    // Every 64th pixel against the reference (the whole image would take the reference too long).
    const auto geometry = proto::stereoGeometry(v, vol->shape());
    ASSERT_TRUE(geometry);
    int worst = 0, overOne = 0, n = 0;
    for (int y = 13; y < 4096; y += 64) {
        for (int x = 29; x < 4096; x += 64, ++n) {
            const double g =
                render::ReferenceRenderer::pixelValue(*vol, *geometry, v, proto::Eye::Left, x, y);
            const int diff = std::abs(int(gl.left.at(x, y)) - proto::quantize(g, 8));
            worst = std::max(worst, diff);
            overOne += diff > 1 ? 1 : 0;
        }
    }
    EXPECT_LE(overOne, n / 1000) << "max " << worst;
    EXPECT_EQ(stats.eyesCast, 1);
}

// round(255 g), not truncation: with W = 1000 around L = 0, hu = 1 gives 255 g = 127.755 (128, where
// truncation gives 127) and hu = -1 gives 127.245 (127); likewise at 16 bits. A uniform volume makes
// every sample exactly hu, so GL must equal the reference exactly here, through both paths.
TEST_P(GlRendererTest, RoundsToNearestLikeTheReference) {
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
                    const StereoPair p = renderGl(vol, v, {.useProjectionCache = cache});
                    for (auto px : p.left.pixels) {
                        ASSERT_EQ(px, expected) << "hu " << hu << " bits " << bits << " cache " << cache;
                    }
                }
            }
        }
    }
}

TEST_P(GlRendererTest, EmptySlabGivesBlack) {
    const auto vol = structuredVolume();
    View v = baseView();
    v.slab.centerMm = 500;  // no plane meets the box
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
        v.mode = mode;
        RenderStats stats;
        const StereoPair p = renderGl(vol, v, {}, &stats);
        EXPECT_EQ(stats.planesCast, 0);
        for (auto px : p.left.pixels) {
            ASSERT_EQ(px, 0);
        }
    }
}

// Each EGL platform on its own (the parameterised tests take the first that starts: the device
// platform, which on Mesa is its software device).
TEST(EglPlatformTest, EachPlatformRendersLikeTheReference) {
    int started = 0;
    for (auto platform : {render::gl::EglPlatform::Device, render::gl::EglPlatform::Surfaceless}) {
        auto ctx = render::gl::EglContext::create(platform);
        if (!ctx) {
            std::printf("EGL platform %d cannot start: %s\n", int(platform), ctx.error().message.c_str());
            continue;
        }
        const std::string how = (*ctx)->description();
        auto gl = render::gl::GlRenderer::create(std::move(*ctx));
        ASSERT_TRUE(gl) << how << ": " << gl.error().message;
        ++started;
        const auto vol = structuredVolume();
        View v = baseView();
        v.rotation = {20, 30};
        auto id = (*gl)->addVolume(vol);
        ASSERT_TRUE(id);
        auto a = (*gl)->render(*id, v, {});
        ASSERT_TRUE(a) << how << ": " << a.error().message;
        render::ReferenceRenderer ref(2);
        auto b = ref.render(*ref.addVolume(vol), v, {});
        ASSERT_TRUE(b);
        const Difference d = compare(a->left, b->left);
        EXPECT_LE(d.shareOverOne, 0.001) << how << ": max " << d.maxCounts;
    }
    if (started == 0) {
        GTEST_SKIP() << "no EGL platform starts here";
    }
}

// A shader that does not compile: the error names the call, the file and carries the driver's log.
TEST(GlProgramTest, CompileErrorNamesFileAndLog) {
    auto ctx = render::gl::OsMesaContext::create();
    if (!ctx) {
        GTEST_SKIP() << ctx.error().message;
    }
    render::gl::GlFunctions gl;
    ASSERT_TRUE(gl.load(**ctx));
    const render::gl::ShaderSource vs{"fullscreen.vert",
                                      "#version 330 core\nvoid main() { gl_Position = vec4(0.0); }\n"};
    const render::gl::ShaderSource fs{"broken.frag",
                                      "#version 330 core\nout vec4 c;\nvoid main() { c = nope; }\n"};
    auto program = render::gl::GlProgram::build(gl, vs, fs, "#define X 1\n");
    ASSERT_FALSE(program);
    EXPECT_EQ(program.error().code, proto::ErrorCode::BackendError);
    EXPECT_NE(program.error().message.find("glCompileShader(broken.frag)"), std::string::npos)
        << program.error().message;
    EXPECT_NE(program.error().message.find("nope"), std::string::npos) << program.error().message;
}

TEST(RendererFactoryTest, MakesWhatItIsAskedFor) {
    auto ref = render::makeRenderer("reference", "auto");
    ASSERT_TRUE(ref);
    EXPECT_EQ((*ref)->name(), "reference");
    EXPECT_FALSE(render::makeRenderer("vulkan", "auto"));
    EXPECT_FALSE(render::makeRenderer("gl", "glx"));
    std::string log;
    auto gl = render::makeRenderer("gl", "auto", [&](const std::string& s) { log += s; });
    if (!gl) {
        GTEST_SKIP() << "no GL backend here: " << gl.error().message;
    }
    EXPECT_EQ((*gl)->name().rfind("gl-", 0), 0u);
    EXPECT_NE(log.find("using"), std::string::npos) << log;
}

// Hardware filtering on both backends (what llvmpipe uses by default), and the manual filter (what
// GPUs use by default) on EGL.
// Run by ctest as GlAutoFallbackTest with glvnd pointed at no EGL vendor (tests/render/CMakeLists.txt),
// so EGL fails the way it does on a machine without one; skipped in the normal run.
TEST(RendererFactoryTest, AutoFallsBackToOsMesaWhenEglFails) {
    if (!std::getenv("SLABCAST_TEST_NO_EGL")) {
        GTEST_SKIP() << "only with SLABCAST_TEST_NO_EGL (ctest's GlAutoFallbackTest)";
    }
    std::string log;
    auto gl = render::makeRenderer("gl", "auto", [&](const std::string& s) { log += s + "\n"; });
    ASSERT_TRUE(gl) << gl.error().message;
    EXPECT_EQ((*gl)->name().rfind("gl-osmesa (", 0), 0u) << (*gl)->name();
    EXPECT_NE(log.find("EGL failed (egl"), std::string::npos) << log;  // names the EGL call
    EXPECT_NE(log.find("using OSMesa"), std::string::npos) << log;
    auto egl = render::makeRenderer("gl", "egl");
    ASSERT_FALSE(egl);
    EXPECT_EQ(egl.error().code, proto::ErrorCode::BackendError);
}

INSTANTIATE_TEST_SUITE_P(Backends, GlRendererTest,
                         ::testing::Values(Backend{"egl", render::gl::VolumeFilter::Hardware, "egl"},
                                           Backend{"osmesa", render::gl::VolumeFilter::Hardware, "osmesa"},
                                           Backend{"egl", render::gl::VolumeFilter::Manual,
                                                   "egl_manual_filter"},
                                           // What a GPU does: the window pass for fresh casts.
                                           Backend{"egl", render::gl::VolumeFilter::Hardware,
                                                   "egl_gpu_window_stage", render::gl::WindowStage::Gpu}),
                         [](const auto& p) { return p.param.label; });
