#include "render/gl/OsMesaContext.hpp"

#include <GL/osmesa.h>

namespace slabcast::render::gl {

proto::Result<std::unique_ptr<OsMesaContext>> OsMesaContext::create() {
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_ACCUM_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           3,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           3,
                           0};
    std::unique_ptr<OsMesaContext> ctx(new OsMesaContext());
    ctx->mContext = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!ctx->mContext) {
        // OSMesa has no error query; a null context is all it says.
        return proto::makeError(proto::ErrorCode::BackendError,
                                "OSMesaCreateContextAttribs(GL 3.3 core): returned no context");
    }
    ctx->mDummyBuffer.assign(4, 0);
    if (auto r = ctx->makeCurrent(); !r) {
        return r.error();
    }
    return ctx;
}

OsMesaContext::~OsMesaContext() {
    if (mContext) {
        auto* c = static_cast<OSMesaContext>(mContext);
        if (OSMesaGetCurrentContext() == c) {
            OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
        }
        OSMesaDestroyContext(c);
    }
}

proto::Result<void> OsMesaContext::makeCurrent() {
    auto* c = static_cast<OSMesaContext>(mContext);
    if (!OSMesaMakeCurrent(c, mDummyBuffer.data(), GL_UNSIGNED_BYTE, 1, 1)) {
        return proto::makeError(proto::ErrorCode::BackendError,
                                "OSMesaMakeCurrent: failed (1x1 RGBA dummy buffer)");
    }
    return {};
}

GlProc OsMesaContext::getProcAddress(const char* name) const {
    return OSMesaGetProcAddress(name);
}

}  // namespace slabcast::render::gl
