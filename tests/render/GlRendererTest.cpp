// What only the GL renderer has, for each way it is made (EGL and OSMesa, hardware and manual filter,
// host and GPU window stage): its name, its flags, the GL_MAX_3D_TEXTURE_SIZE refusal; each EGL
// platform on its own; shader errors; and the factory (including the EGL -> OSMesa fallback). The
// comparisons with the reference, the cache tests and the extremes run for GL as for every renderer
// in RendererConformanceTest.cpp.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <ostream>

#include "ConformanceViews.hpp"
#include "GlTestRenderers.hpp"
#include "RenderComparison.hpp"
#include "TestVolumes.hpp"
#include "render/Backends.hpp"
#include "render/ReferenceRenderer.hpp"
#include "render/RendererFactory.hpp"
#include "render/gl/EglContext.hpp"
#include "render/gl/GlProgram.hpp"
#include "render/gl/GlRenderer.hpp"
#include "render/gl/OsMesaContext.hpp"

using namespace slabcast;
using namespace slabcast::rendertest;
using proto::View;

namespace {

struct Backend {
    std::string api;  // egl or osmesa
    render::gl::VolumeFilter filter = render::gl::VolumeFilter::Auto;
    std::string label;
    render::gl::WindowStage window = render::gl::WindowStage::Auto;  // Host here (llvmpipe)
};

void PrintTo(const Backend& b, std::ostream* os) {
    *os << b.label;
}

class GlRendererTest : public ::testing::TestWithParam<Backend> {
  protected:
    void SetUp() override {
        auto gl = makeGl(GetParam().api, GetParam().filter, GetParam().window);
        if (!gl) {
            GTEST_SKIP() << GetParam().api << " backend cannot start here: " << gl.error().message;
        }
        mGl = std::move(*gl);
    }

    std::unique_ptr<render::gl::GlRenderer> mGl;
};

}  // namespace

TEST_P(GlRendererTest, NameSaysBackendAndRenderer) {
    EXPECT_EQ(mGl->name().rfind("gl-" + GetParam().api + " (", 0), 0u) << mGl->name();
    EXPECT_EQ(mGl->manualFilter(), GetParam().filter == render::gl::VolumeFilter::Manual);
    // Mesa's software rasterizers window fresh casts on the host unless told otherwise.
    EXPECT_EQ(mGl->hostWindow(), GetParam().window != render::gl::WindowStage::Gpu);
    EXPECT_NE(mGl->name().find(mGl->glRenderer()), std::string::npos);
}

TEST_P(GlRendererTest, RefusesVolumesOverTheTextureLimit) {
    auto tooWide = testvol::uniformVolume({mGl->max3dTextureSize() + 1, 1, 1}, {1, 1, 1}, 0);
    auto id = mGl->addVolume(tooWide);
    ASSERT_FALSE(id);
    EXPECT_NE(id.error().message.find("GL_MAX_3D_TEXTURE_SIZE"), std::string::npos) << id.error().message;
}

// The cast runs only over the slab's screen rectangle (render/gl/SlabScreenRect.hpp) and clears the
// rest: every pixel must come out as the cast over the whole image gives it (SLABCAST_GL_SCREEN_RECT=0),
// exactly, in every mode, at both bit depths, from the cache and not, zoomed out, panned, rotated, in
// stereo and mono, and for a slab that misses the volume.
// The brick skip (GlBrickBounds.hpp) is exact: every mip and minip view of the conformance suite
// (ConformanceViews.cpp; its mip views as minip too) is the same bytes with it and without, fresh
// casts and through the cache. (Its gain on llvmpipe is measured in server/render/README.md.)
TEST_P(GlRendererTest, BrickSkipGivesTheSameBitsOnEveryConformanceView) {
    int compared = 0;
    everyConformanceView([&](const ConformanceView& c) {
        if (c.view.depthFalloffPerMm != 0.0 || c.view.mode == proto::ProjectionMode::Mean ||
            c.view.image.width * c.view.image.height > 1 << 20) {
            return;
        }
        auto id = mGl->addVolume(c.volume);
        ASSERT_TRUE(id) << id.error().message;
        for (auto mode : {proto::ProjectionMode::Mip, proto::ProjectionMode::MinIp}) {
            View v = c.view;
            v.mode = mode;
            for (bool cache : {false, true}) {
                auto plain = mGl->render(*id, v, {.useProjectionCache = false, .brickSkip = false});
                auto skipped = mGl->render(*id, v, {.useProjectionCache = cache, .brickSkip = true});
                ASSERT_TRUE(plain && skipped) << c.name;
                EXPECT_EQ(plain->left.pixels, skipped->left.pixels) << c.name << " left";
                EXPECT_EQ(plain->right.pixels, skipped->right.pixels) << c.name << " right";
                ++compared;
            }
        }
    });
    EXPECT_GT(compared, 400);
}

TEST_P(GlRendererTest, ScreenRectangleLeavesEveryPixelAsTheWholeImageCast) {
    ::setenv("SLABCAST_GL_SCREEN_RECT", "0", 1);
    auto whole = makeGl(GetParam().api, GetParam().filter, GetParam().window);
    ::unsetenv("SLABCAST_GL_SCREEN_RECT");
    ASSERT_TRUE(whole) << whole.error().message;
    const auto vol = structuredVolume();
    const auto idRect = mGl->addVolume(vol);
    const auto idWhole = (*whole)->addVolume(vol);
    ASSERT_TRUE(idRect && idWhole);
    struct Case {
        double zoom, panX, panY, rotX, rotY, parallax, falloff, centre;
    };
    const Case cases[] = {{1, 0, 0, 0, 0, 1, 0, 0},          {0.4, 0, 0, 0, 0, 3, 0, 0},
                          {0.3, 12, -9, 0, 0, 1, 0, 4},      {0.5, 0, 0, 25, -35, 2, 0, 0},
                          {0.25, -6, 4, 70, 40, 1, 0.05, 0}, {0.5, 0, 0, -10, 100, 0, 0, 0},
                          {0.6, 0, 0, 0, 0, 1, 0, 400},      {3, 2, 2, 15, 15, 1, 0, 0}};
    int compared = 0;
    for (const Case& c : cases) {
        for (auto mode :
             {proto::ProjectionMode::Mip, proto::ProjectionMode::MinIp, proto::ProjectionMode::Mean}) {
            for (int bits : {8, 16}) {
                for (bool cache : {false, true}) {
                    View v = baseView();
                    v.zoom = c.zoom;
                    v.panMm = {c.panX, c.panY};
                    v.rotation = {c.rotX, c.rotY};
                    v.stereo.parallaxDeg = c.parallax;
                    v.depthFalloffPerMm = c.falloff;
                    v.slab.centerMm = c.centre;
                    v.mode = mode;
                    v.image.bits = bits;
                    const render::RenderOptions options{cache};
                    auto a = mGl->render(*idRect, v, options);
                    auto b = (*whole)->render(*idWhole, v, options);
                    ASSERT_TRUE(a && b);
                    EXPECT_EQ(a->left.pixels, b->left.pixels)
                        << "zoom " << c.zoom << " rotation " << c.rotX << "," << c.rotY << " mode "
                        << proto::projectionModeName(mode) << " bits " << bits << " cache " << cache;
                    EXPECT_EQ(a->right.pixels, b->right.pixels);
                    ++compared;
                }
            }
        }
    }
    EXPECT_EQ(compared, 8 * 3 * 2 * 2);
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

// A name that is not in render/Backends.hpp is refused, and the message lists the ones that are.
TEST(RendererFactoryTest, RejectsUnknownNamesListingTheValidOnes) {
    for (const std::string bad : {"vulkan", "", "GL", "cpu ", "auto,gl"}) {
        auto r = render::makeRenderer(bad, "auto");
        ASSERT_FALSE(r) << "'" << bad << "'";
        EXPECT_EQ(r.error().code, proto::ErrorCode::OutOfRange);
        EXPECT_NE(r.error().message.find("'" + bad + "'"), std::string::npos) << r.error().message;
        for (const render::BackendSpec& spec : render::BACKENDS) {
            EXPECT_NE(r.error().message.find(std::string(spec.name)), std::string::npos)
                << spec.name << " missing from: " << r.error().message;
        }
        EXPECT_NE(r.error().message.find(render::specList(render::BACKENDS)), std::string::npos)
            << r.error().message;
    }
    auto glx = render::makeRenderer("gl", "glx");
    ASSERT_FALSE(glx);
    EXPECT_NE(glx.error().message.find(render::specList(render::GL_APIS)), std::string::npos)
        << glx.error().message;
}

// Every listed backend but auto (BackendProbeTest's) is made, and says it is the one asked for.
TEST(RendererFactoryTest, MakesEveryListedBackend) {
    for (const render::BackendSpec& spec : render::BACKENDS) {
        const std::string name(spec.name);
        if (name == render::AUTO_BACKEND) {
            continue;
        }
        auto made = render::makeBackend(name, "auto");
        if (!made && name == "gl") {
            std::printf("gl cannot start here: %s\n", made.error().message.c_str());
            continue;
        }
        ASSERT_TRUE(made) << name << ": " << made.error().message;
        EXPECT_EQ(made->backend, name);
        EXPECT_EQ(made->renderer->name().rfind(name, 0), 0u) << made->renderer->name();
    }
}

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

// Hardware filtering on both backends (what llvmpipe uses by default), and the manual filter (what
// GPUs use by default) on EGL.
INSTANTIATE_TEST_SUITE_P(Backends, GlRendererTest,
                         ::testing::Values(Backend{"egl", render::gl::VolumeFilter::Hardware, "egl"},
                                           Backend{"osmesa", render::gl::VolumeFilter::Hardware, "osmesa"},
                                           Backend{"egl", render::gl::VolumeFilter::Manual,
                                                   "egl_manual_filter"},
                                           // What a GPU does: the window pass for fresh casts.
                                           Backend{"egl", render::gl::VolumeFilter::Hardware,
                                                   "egl_gpu_window_stage", render::gl::WindowStage::Gpu}),
                         [](const auto& p) { return p.param.label; });
