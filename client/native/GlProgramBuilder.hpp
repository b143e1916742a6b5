#pragma once
// Compiles and links one GLSL program from embedded sources; errors carry the shader's file name and
// its info log. Main thread (the window's context).

#include <string>
#include <string_view>

#include "GlApi.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::viewer {

proto::Result<GLuint> buildProgram(const GlApi& gl, std::string_view vertexName,
                                   std::string_view vertexSource, std::string_view fragmentName,
                                   std::string_view fragmentSource);

}  // namespace slabcast::viewer
