#include "GlProgramBuilder.hpp"

#include <vector>

namespace slabcast::viewer {

using proto::ErrorCode;
using proto::makeError;

namespace {

proto::Result<GLuint> compile(const GlApi& gl, GLenum type, std::string_view name, std::string_view source) {
    const GLuint shader = gl.CreateShader(type);
    const GLchar* text = source.data();
    const GLint length = static_cast<GLint>(source.size());
    gl.ShaderSource(shader, 1, &text, &length);
    gl.CompileShader(shader);
    GLint ok = GL_FALSE;
    gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (ok != GL_TRUE) {
        std::vector<char> log(4096);
        gl.GetShaderInfoLog(shader, static_cast<GLsizei>(log.size()), nullptr, log.data());
        gl.DeleteShader(shader);
        return makeError(ErrorCode::BackendError, "glCompileShader " + std::string(name) + ": " + log.data());
    }
    return shader;
}

}  // namespace

proto::Result<GLuint> buildProgram(const GlApi& gl, std::string_view vertexName,
                                   std::string_view vertexSource, std::string_view fragmentName,
                                   std::string_view fragmentSource) {
    auto vs = compile(gl, GL_VERTEX_SHADER, vertexName, vertexSource);
    if (!vs) {
        return vs.error();
    }
    auto fs = compile(gl, GL_FRAGMENT_SHADER, fragmentName, fragmentSource);
    if (!fs) {
        gl.DeleteShader(vs.value());
        return fs.error();
    }
    const GLuint program = gl.CreateProgram();
    gl.AttachShader(program, vs.value());
    gl.AttachShader(program, fs.value());
    gl.LinkProgram(program);
    gl.DeleteShader(vs.value());
    gl.DeleteShader(fs.value());
    GLint ok = GL_FALSE;
    gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
    if (ok != GL_TRUE) {
        std::vector<char> log(4096);
        gl.GetProgramInfoLog(program, static_cast<GLsizei>(log.size()), nullptr, log.data());
        gl.DeleteProgram(program);
        return makeError(ErrorCode::BackendError, "glLinkProgram " + std::string(vertexName) + " + " +
                                                      std::string(fragmentName) + ": " + log.data());
    }
    return program;
}

}  // namespace slabcast::viewer
