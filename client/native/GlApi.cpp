#include "GlApi.hpp"

// GL comes from GlApi (glcorearb.h); GLFW must not pull in the old GL/gl.h.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

namespace slabcast::viewer {

proto::Result<GlApi> GlApi::load() {
    GlApi gl;
    const char* missing = nullptr;
    auto get = [&missing](auto& pointer, const char* name) {
        pointer = reinterpret_cast<std::remove_reference_t<decltype(pointer)>>(glfwGetProcAddress(name));
        if (!pointer && !missing) {
            missing = name;
        }
    };
#define SLABCAST_GL(name) get(gl.name, "gl" #name)
    SLABCAST_GL(ActiveTexture);
    SLABCAST_GL(AttachShader);
    SLABCAST_GL(BindTexture);
    SLABCAST_GL(BindVertexArray);
    SLABCAST_GL(BlendFunc);
    SLABCAST_GL(Clear);
    SLABCAST_GL(ClearColor);
    SLABCAST_GL(CompileShader);
    SLABCAST_GL(CreateProgram);
    SLABCAST_GL(CreateShader);
    SLABCAST_GL(DeleteProgram);
    SLABCAST_GL(DeleteShader);
    SLABCAST_GL(DeleteTextures);
    SLABCAST_GL(DeleteVertexArrays);
    SLABCAST_GL(Disable);
    SLABCAST_GL(DrawArrays);
    SLABCAST_GL(DrawBuffer);
    SLABCAST_GL(Enable);
    SLABCAST_GL(Finish);
    SLABCAST_GL(GenTextures);
    SLABCAST_GL(GenVertexArrays);
    SLABCAST_GL(GetBooleanv);
    SLABCAST_GL(GetError);
    SLABCAST_GL(GetProgramInfoLog);
    SLABCAST_GL(GetProgramiv);
    SLABCAST_GL(GetShaderInfoLog);
    SLABCAST_GL(GetShaderiv);
    SLABCAST_GL(GetString);
    SLABCAST_GL(GetUniformLocation);
    SLABCAST_GL(LinkProgram);
    SLABCAST_GL(PixelStorei);
    SLABCAST_GL(ReadBuffer);
    SLABCAST_GL(ReadPixels);
    SLABCAST_GL(ShaderSource);
    SLABCAST_GL(TexImage2D);
    SLABCAST_GL(TexParameteri);
    SLABCAST_GL(Uniform1i);
    SLABCAST_GL(Uniform2f);
    SLABCAST_GL(Uniform3f);
    SLABCAST_GL(Uniform4f);
    SLABCAST_GL(UseProgram);
    SLABCAST_GL(Viewport);
#undef SLABCAST_GL
    if (missing) {
        return proto::makeError(
            proto::ErrorCode::BackendError,
            std::string("glfwGetProcAddress: ") + missing + " is missing (OpenGL 3.3 core needed)");
    }
    return gl;
}

}  // namespace slabcast::viewer
