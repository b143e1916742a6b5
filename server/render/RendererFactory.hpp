#pragma once
// Makes a renderer by name, for the CLI and the server: a backend of render/Backends.hpp ("auto",
// "gl", "cpu", "reference"); for gl, a glApi of the same file: "egl" (EGL device platform, then
// surfaceless), "osmesa", or "auto" (EGL first, OSMesa when EGL fails; the log callback says which
// was used and why). "auto" probes every backend Backends.hpp marks as probed (BackendProbe.hpp: a
// check against the reference, then a short timing) and keeps the fastest that passed; the log gets
// the choice with every candidate's timing or why it was rejected. The renderer must then be used
// from the calling thread (the GL context is current there). The environment variable
// SLABCAST_GL_FILTER (hardware|manual) overrides how the GL renderer filters the volume
// (gl/GlRenderer.hpp). An unknown name is refused (OutOfRange) with the valid ones listed.

#include <functional>
#include <memory>
#include <string>

#include "render/Renderer.hpp"

namespace slabcast::render {

// The construction-time quality knobs, by the names of Backends.hpp FILTERS and PRECISIONS. The CPU
// renderer has one filter (exact) and one precision (unorm16: int16 voxels); other values are refused
// for it (Unsupported) with the reason.
struct RendererTuning {
    std::string filter = "auto";
    std::string precision = "unorm16";
};

struct MadeRenderer {
    std::string backend;  // the backend that renders: what "auto" chose, else the one asked for
    std::unique_ptr<Renderer> renderer;
};

// eglDevice >= 0: gl through EGL renders on that EGL device only (gl/EglContext.hpp listEglDevices).
proto::Result<MadeRenderer> makeBackend(const std::string& backend, const std::string& glApi = "auto",
                                        const std::function<void(const std::string&)>& log = {},
                                        const RendererTuning& tuning = {}, int eglDevice = -1);

// makeBackend's renderer.
proto::Result<std::unique_ptr<Renderer>> makeRenderer(const std::string& backend,
                                                      const std::string& glApi = "auto",
                                                      const std::function<void(const std::string&)>& log = {},
                                                      const RendererTuning& tuning = {});

}  // namespace slabcast::render
