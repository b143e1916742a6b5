#include "render/RendererFactory.hpp"

#include <cstdlib>

#include "render/HeapTuning.hpp"
#include "render/ReferenceRenderer.hpp"
#include "render/cpu/CpuRenderer.hpp"
#include "render/gl/EglContext.hpp"
#include "render/gl/GlRenderer.hpp"
#include "render/gl/OsMesaContext.hpp"

namespace slabcast::render {

using proto::ErrorCode;
using proto::makeError;

namespace {

// SLABCAST_GL_FILTER=hardware|manual overrides the automatic choice (gl/GlRenderer.hpp), for
// measurements on one device.
gl::VolumeFilter filterFromEnvironment() {
    const char* env = std::getenv("SLABCAST_GL_FILTER");
    const std::string f = env ? env : "";
    return f == "hardware" ? gl::VolumeFilter::Hardware
           : f == "manual" ? gl::VolumeFilter::Manual
                           : gl::VolumeFilter::Auto;
}

// SLABCAST_GL_WINDOW=gpu|host overrides where fresh casts are windowed (gl/GlRenderer.hpp).
gl::WindowStage windowFromEnvironment() {
    const char* env = std::getenv("SLABCAST_GL_WINDOW");
    const std::string w = env ? env : "";
    return w == "gpu" ? gl::WindowStage::Gpu : w == "host" ? gl::WindowStage::Host : gl::WindowStage::Auto;
}

template <class Context>
proto::Result<std::unique_ptr<Renderer>> glOn(proto::Result<std::unique_ptr<Context>> context) {
    if (!context) {
        return context.error();
    }
    auto renderer =
        gl::GlRenderer::create(std::move(*context), filterFromEnvironment(), windowFromEnvironment());
    if (!renderer) {
        return renderer.error();
    }
    return std::unique_ptr<Renderer>(std::move(*renderer));
}

}  // namespace

proto::Result<std::unique_ptr<Renderer>> makeRenderer(const std::string& backend, const std::string& glApi,
                                                      const std::function<void(const std::string&)>& log) {
    auto say = [&](const std::string& s) {
        if (log) {
            log(s);
        }
    };
    keepFrameBuffersOnHeap();
    if (backend == "reference") {
        return std::unique_ptr<Renderer>(std::make_unique<ReferenceRenderer>());
    }
    if (backend == "cpu") {
        return std::unique_ptr<Renderer>(std::make_unique<cpu::CpuRenderer>());
    }
    if (backend != "gl") {
        return makeError(ErrorCode::OutOfRange, "backend must be gl, cpu or reference, got '" + backend + "'");
    }
    if (glApi == "egl") {
        return glOn(gl::EglContext::create());
    }
    if (glApi == "osmesa") {
        return glOn(gl::OsMesaContext::create());
    }
    if (glApi != "auto") {
        return makeError(ErrorCode::OutOfRange, "gl api must be auto, egl or osmesa, got '" + glApi + "'");
    }
    auto egl = glOn(gl::EglContext::create());
    if (egl) {
        say("gl: using EGL: " + (*egl)->name());
        return egl;
    }
    say("gl: EGL failed (" + egl.error().message + "); trying OSMesa");
    auto osmesa = glOn(gl::OsMesaContext::create());
    if (osmesa) {
        say("gl: using OSMesa: " + (*osmesa)->name());
        return osmesa;
    }
    return makeError(ErrorCode::BackendError, "gl: EGL failed (" + egl.error().message +
                                                  "); OSMesa failed (" + osmesa.error().message + ")");
}

}  // namespace slabcast::render
