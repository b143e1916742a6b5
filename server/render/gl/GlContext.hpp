#pragma once
// A GL 3.3 core context with no window (EGL device or surfaceless, or OSMesa): the renderer draws
// into its own framebuffer objects. Created, made current and used by one thread, the one that
// renders; destroying it releases the display/context it owns.

#include <string>

#include "slabcast/proto/Result.hpp"

namespace slabcast::render::gl {

using GlProc = void (*)();

class GlContext {
  public:
    virtual ~GlContext() = default;

    // "egl" or "osmesa": the prefix of the backend's calls, and what name() reports.
    virtual std::string apiName() const = 0;
    // How the context was made, for logs: e.g. "EGL device 0 (EGL_EXT_platform_device)".
    virtual std::string description() const = 0;
    // Makes the context current on the calling thread (always calls the API: with two backends in
    // one process, only the caller knows which one the GL dispatch points at).
    virtual proto::Result<void> makeCurrent() = 0;
    // The backend's GetProcAddress; null when the function does not exist.
    virtual GlProc getProcAddress(const char* name) const = 0;
};

}  // namespace slabcast::render::gl
