#pragma once
// A linked GLSL program made from embedded shader sources (shaders/), with #defines inserted after
// the #version line so that one file gives several specialised variants. Compile and link errors
// carry the shader's file name and the driver's info log. Owned and used by the context's thread.

#include <string>
#include <string_view>

#include "render/gl/GlFunctions.hpp"

namespace slabcast::render::gl {

struct ShaderSource {
    std::string_view fileName;  // e.g. "slab_project.frag", for error messages
    std::string_view text;
};

class GlProgram {
  public:
    GlProgram() = default;
    GlProgram(GlProgram&& other) noexcept;
    GlProgram& operator=(GlProgram&& other) noexcept;
    GlProgram(const GlProgram&) = delete;
    GlProgram& operator=(const GlProgram&) = delete;
    ~GlProgram();

    // defines: lines such as "#define MODE 1\n", inserted after #version.
    static proto::Result<GlProgram> build(const GlFunctions& gl, const ShaderSource& vertex,
                                          const ShaderSource& fragment, const std::string& defines);

    GLuint id() const { return mId; }
    // -1 when the uniform does not exist or was optimised away (glUniform ignores -1).
    GLint uniform(const char* name) const { return mGl->GetUniformLocation(mId, name); }

  private:
    const GlFunctions* mGl = nullptr;
    GLuint mId = 0;
};

}  // namespace slabcast::render::gl
