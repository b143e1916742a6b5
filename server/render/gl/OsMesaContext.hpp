#pragma once
// A GL 3.3 core context through OSMesa (Mesa's off-screen library, llvmpipe), the fallback when EGL
// cannot start. OSMesa needs a colour buffer to make a context current, so it gets a 1x1 dummy one;
// the renderer draws into its own framebuffer objects. One thread creates, uses and destroys it.

#include <memory>
#include <string>
#include <vector>

#include "render/gl/GlContext.hpp"

namespace slabcast::render::gl {

class OsMesaContext final : public GlContext {
  public:
    static proto::Result<std::unique_ptr<OsMesaContext>> create();
    ~OsMesaContext() override;
    OsMesaContext(const OsMesaContext&) = delete;
    OsMesaContext& operator=(const OsMesaContext&) = delete;

    std::string apiName() const override { return "osmesa"; }
    std::string description() const override { return "OSMesa (OSMesaCreateContextAttribs, core profile)"; }
    proto::Result<void> makeCurrent() override;
    GlProc getProcAddress(const char* name) const override;

  private:
    OsMesaContext() = default;

    void* mContext =
        nullptr;  // OSMesaContext, kept opaque so that osmesa.h (and its GL/gl.h) stays in the .cpp
    std::vector<unsigned char> mDummyBuffer;
};

}  // namespace slabcast::render::gl
