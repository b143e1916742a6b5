// The EGL device platform (EGL_EXT_platform_device: a GPU without a display server). Exits 77 (ctest's
// skip) where there is no EGL device or the only one is Mesa's software device; otherwise renders a
// generated volume and checks it against the float64 reference within the GL tests' tolerance.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "TestVolumes.hpp"
#include "render/ReferenceRenderer.hpp"
#include "render/gl/EglContext.hpp"
#include "render/gl/GlRenderer.hpp"

using namespace slabcast;

int main() {
    auto ctx = render::gl::EglContext::create(render::gl::EglPlatform::Device);
    if (!ctx) {
        std::printf("SKIP: no EGL device: %s\n", ctx.error().message.c_str());
        return 77;
    }
    auto gl = render::gl::GlRenderer::create(std::move(*ctx));
    if (!gl) {
        std::printf("FAIL: EGL device context made, renderer not: %s\n", gl.error().message.c_str());
        return 1;
    }
    const std::string renderer = (*gl)->glRenderer();
    for (const char* software : {"llvmpipe", "softpipe", "swrast"}) {
        if (renderer.find(software) != std::string::npos) {
            std::printf("SKIP: the only EGL device is software (%s)\n", renderer.c_str());
            return 77;
        }
    }
    std::printf("%s via %s\n", (*gl)->name().c_str(), (*gl)->context().description().c_str());

    auto vol = testvol::randomVolume({48, 40, 24}, {0.8, 0.8, 2.5}, -1000, 1000, 3);
    render::ReferenceRenderer ref;
    proto::View v = proto::View::defaults();
    v.image.width = 128;
    v.image.height = 96;
    v.slab.thicknessMm = 25;
    v.rotation = {20, 30};
    v.window = {0, 2000};
    auto idGl = (*gl)->addVolume(vol);
    auto idRef = ref.addVolume(vol);
    if (!idGl || !idRef) {
        std::printf("FAIL: addVolume\n");
        return 1;
    }
    int failures = 0;
    for (auto mode :
         {proto::ProjectionMode::Mip, proto::ProjectionMode::MinIp, proto::ProjectionMode::Mean}) {
        v.mode = mode;
        auto a = (*gl)->render(*idGl, v, {});
        auto b = ref.render(*idRef, v, {});
        if (!a || !b) {
            std::printf("FAIL: render: %s\n", !a ? a.error().message.c_str() : b.error().message.c_str());
            return 1;
        }
        int worst = 0;
        std::size_t over = 0;
        for (std::size_t i = 0; i < a->left.pixels.size(); ++i) {
            const int d = std::abs(int(a->left.pixels[i]) - int(b->left.pixels[i]));
            worst = std::max(worst, d);
            over += d > 1 ? 1 : 0;
        }
        // GPUs filter with 8-bit weights, so allow up to 1% here (the accuracy bench reports more).
        const bool ok = over <= a->left.pixels.size() / 100 && worst <= 16;
        std::printf("%s %s: max %d counts, %zu pixels over 1\n", ok ? "ok" : "FAIL",
                    std::string(proto::projectionModeName(mode)).c_str(), worst, over);
        failures += ok ? 0 : 1;
    }
    return failures ? 1 : 0;
}
