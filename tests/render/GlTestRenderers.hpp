#pragma once
// GL renderers made the way the render tests want them: on a named API (egl: any EGL platform, the
// device first; osmesa) with a given filter and window stage, bypassing the factory's environment
// overrides. A renderer that cannot start returns why.

#include <memory>
#include <string>

#include "render/gl/EglContext.hpp"
#include "render/gl/GlRenderer.hpp"
#include "render/gl/OsMesaContext.hpp"

namespace slabcast::rendertest {

inline proto::Result<std::unique_ptr<render::gl::GlRenderer>> makeGl(
    const std::string& api, render::gl::VolumeFilter filter = render::gl::VolumeFilter::Auto,
    render::gl::WindowStage window = render::gl::WindowStage::Auto) {
    if (api == "egl") {
        auto ctx = render::gl::EglContext::create(render::gl::EglPlatform::Any);
        if (!ctx) {
            return ctx.error();
        }
        return render::gl::GlRenderer::create(std::move(*ctx), filter, window);
    }
    auto ctx = render::gl::OsMesaContext::create();
    if (!ctx) {
        return ctx.error();
    }
    return render::gl::GlRenderer::create(std::move(*ctx), filter, window);
}

}  // namespace slabcast::rendertest
