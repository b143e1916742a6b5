#include "render/gl/GlFunctions.hpp"

#include <cstdio>

namespace slabcast::render::gl {

proto::Result<void> GlFunctions::load(const GlContext& context) {
    const std::string procCall = context.apiName() == "osmesa" ? "OSMesaGetProcAddress" : "eglGetProcAddress";
#define SLABCAST_GL_LOAD(type, name)                                                                   \
    name = reinterpret_cast<type>(context.getProcAddress("gl" #name));                                 \
    if (!name) {                                                                                       \
        return proto::makeError(proto::ErrorCode::BackendError, procCall + ": gl" #name " not found"); \
    }
    SLABCAST_GL_FUNCTIONS(SLABCAST_GL_LOAD)
#undef SLABCAST_GL_LOAD
    return {};
}

std::string glErrorName(GLenum code) {
    switch (code) {
        case GL_NO_ERROR:
            return "GL_NO_ERROR";
        case GL_INVALID_ENUM:
            return "GL_INVALID_ENUM";
        case GL_INVALID_VALUE:
            return "GL_INVALID_VALUE";
        case GL_INVALID_OPERATION:
            return "GL_INVALID_OPERATION";
        case GL_INVALID_FRAMEBUFFER_OPERATION:
            return "GL_INVALID_FRAMEBUFFER_OPERATION";
        case GL_OUT_OF_MEMORY:
            return "GL_OUT_OF_MEMORY";
        case 0x0507:  // GL_CONTEXT_LOST (GL 4.5, KHR_robustness): the render worker makes its renderer again
            return "GL_CONTEXT_LOST";
        default:
            return "GL error 0x" + [&] {
                char buf[16];
                std::snprintf(buf, sizeof buf, "%04X", code);
                return std::string(buf);
            }();
    }
}

}  // namespace slabcast::render::gl
