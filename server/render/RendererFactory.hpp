#pragma once
// Makes a renderer by name, for the CLI and the server: backend "gl" or "reference"; for gl, glApi
// "egl" (EGL device platform, then surfaceless), "osmesa", or "auto" (EGL first, OSMesa when EGL
// fails; the log callback says which was used and why). The renderer must then be used from the
// calling thread (the GL context is current there). The environment variable SLABCAST_GL_FILTER
// (hardware|manual) overrides how the GL renderer filters the volume (gl/GlRenderer.hpp).

#include <functional>
#include <memory>
#include <string>

#include "render/Renderer.hpp"

namespace slabcast::render {

proto::Result<std::unique_ptr<Renderer>> makeRenderer(
    const std::string& backend, const std::string& glApi = "auto",
    const std::function<void(const std::string&)>& log = {});

}  // namespace slabcast::render
