#include "render/RendererFactory.hpp"

#include <cstdlib>

#include "render/BackendProbe.hpp"
#include "render/Backends.hpp"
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

gl::VolumeFilter glFilter(const RendererTuning& tuning) {
    return tuning.filter == "hardware"  ? gl::VolumeFilter::Hardware
           : tuning.filter == "exact"   ? gl::VolumeFilter::Manual
           : tuning.filter == "nearest" ? gl::VolumeFilter::Nearest
                                        : filterFromEnvironment();
}

gl::TexturePrecision glPrecision(const RendererTuning& tuning) {
    return tuning.precision == "half"          ? gl::TexturePrecision::Half
           : tuning.precision == "u8_windowed" ? gl::TexturePrecision::U8Windowed
                                               : gl::TexturePrecision::Unorm16;
}

template <class Context>
proto::Result<std::unique_ptr<Renderer>> glOn(proto::Result<std::unique_ptr<Context>> context,
                                              const RendererTuning& tuning) {
    if (!context) {
        return context.error();
    }
    auto renderer = gl::GlRenderer::create(std::move(*context), glFilter(tuning), windowFromEnvironment(),
                                           glPrecision(tuning));
    if (!renderer) {
        return renderer.error();
    }
    return std::unique_ptr<Renderer>(std::move(*renderer));
}

proto::Result<std::unique_ptr<Renderer>> makeGl(const std::string& glApi,
                                                const std::function<void(const std::string&)>& say,
                                                const RendererTuning& tuning, int eglDevice) {
    if (glApi == "egl" || eglDevice >= 0) {
        return glOn(gl::EglContext::create(gl::EglPlatform::Any, eglDevice), tuning);
    }
    if (glApi == "osmesa") {
        return glOn(gl::OsMesaContext::create(), tuning);
    }
    auto egl = glOn(gl::EglContext::create(), tuning);
    if (egl) {
        say("gl: using EGL: " + (*egl)->name());
        return egl;
    }
    say("gl: EGL failed (" + egl.error().message + "); trying OSMesa");
    auto osmesa = glOn(gl::OsMesaContext::create(), tuning);
    if (osmesa) {
        say("gl: using OSMesa: " + (*osmesa)->name());
        return osmesa;
    }
    return makeError(ErrorCode::BackendError, "gl: EGL failed (" + egl.error().message +
                                                  "); OSMesa failed (" + osmesa.error().message + ")");
}

// One backend that is not "auto".
proto::Result<std::unique_ptr<Renderer>> makeOne(const std::string& backend, const std::string& glApi,
                                                 const std::function<void(const std::string&)>& say,
                                                 const RendererTuning& tuning, int eglDevice) {
    if (backend != "gl" && (tuning.filter != "auto" && tuning.filter != "exact")) {
        return makeError(ErrorCode::Unsupported,
                         backend + ": the only filter is exact (float32 trilinear); filter " + tuning.filter +
                             " is a gl knob");
    }
    if (backend != "gl" && tuning.precision != "unorm16") {
        return makeError(ErrorCode::Unsupported,
                         backend + ": reads the int16 voxels in place (precision unorm16); " +
                             tuning.precision + " is a gl knob");
    }
    if (backend == "reference") {
        return std::unique_ptr<Renderer>(std::make_unique<ReferenceRenderer>());
    }
    if (backend == "cpu") {
        return std::unique_ptr<Renderer>(std::make_unique<cpu::CpuRenderer>());
    }
    if (backend == "gl") {
        return makeGl(glApi, say, tuning, eglDevice);
    }
    return makeError(ErrorCode::Internal,
                     "backend " + backend + " is listed in render/Backends.hpp but not made");
}

}  // namespace

proto::Result<MadeRenderer> makeBackend(const std::string& backend, const std::string& glApi,
                                        const std::function<void(const std::string&)>& log,
                                        const RendererTuning& tuning, int eglDevice) {
    auto say = [&](const std::string& s) {
        if (log) {
            log(s);
        }
    };
    if (!isBackend(backend)) {
        return makeError(ErrorCode::OutOfRange,
                         "backend must be " + specList(BACKENDS) + ", got '" + backend + "'");
    }
    if (!hasSpec(GL_APIS, glApi)) {
        return makeError(ErrorCode::OutOfRange,
                         "gl api must be " + specList(GL_APIS) + ", got '" + glApi + "'");
    }
    if (!hasSpec(FILTERS, tuning.filter)) {
        return makeError(ErrorCode::OutOfRange,
                         "filter must be " + specList(FILTERS) + ", got '" + tuning.filter + "'");
    }
    if (!hasSpec(PRECISIONS, tuning.precision)) {
        return makeError(ErrorCode::OutOfRange, "texture precision must be " + specList(PRECISIONS) +
                                                    ", got '" + tuning.precision + "'");
    }
    keepFrameBuffersOnHeap();
    if (backend != AUTO_BACKEND) {
        auto renderer = makeOne(backend, glApi, say, tuning, eglDevice);
        if (!renderer) {
            return renderer.error();
        }
        return MadeRenderer{backend, std::move(*renderer)};
    }
    std::vector<ProbeCandidate> candidates;
    for (const BackendSpec& spec : BACKENDS) {
        if (spec.probed) {
            const std::string name(spec.name);
            candidates.push_back({name, [name, glApi, say, tuning, eglDevice] {
                                      return makeOne(name, glApi, say, tuning, eglDevice);
                                  }});
        }
    }
    auto choice = probeBackends(candidates);
    if (!choice) {
        return choice.error();
    }
    say(choice->summary);
    return MadeRenderer{choice->backend, std::move(choice->renderer)};
}

proto::Result<std::unique_ptr<Renderer>> makeRenderer(const std::string& backend, const std::string& glApi,
                                                      const std::function<void(const std::string&)>& log,
                                                      const RendererTuning& tuning) {
    auto made = makeBackend(backend, glApi, log, tuning);
    if (!made) {
        return made.error();
    }
    return std::move(made->renderer);
}

}  // namespace slabcast::render
