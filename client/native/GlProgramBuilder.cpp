#include "GlProgramBuilder.hpp"

#include <optional>
#include <vector>

namespace slabcast::viewer {

using proto::ErrorCode;
using proto::makeError;

namespace {

// After glCompileShader or glLinkProgram: the object's info log when the step failed (the object is
// then deleted), nullopt when it succeeded. GL gives shaders and programs getters of their own.
template <typename GetStatus, typename GetLog, typename Delete>
std::optional<std::string> failureLog(GLuint object, GLenum status, GetStatus getStatus, GetLog getLog,
                                      Delete remove) {
    GLint ok = GL_FALSE;
    getStatus(object, status, &ok);
    if (ok == GL_TRUE) {
        return std::nullopt;
    }
    std::vector<char> log(4096);
    getLog(object, static_cast<GLsizei>(log.size()), nullptr, log.data());
    remove(object);
    return std::string(log.data());
}

proto::Result<GLuint> compile(const GlApi& gl, GLenum type, std::string_view name, std::string_view source) {
    const GLuint shader = gl.CreateShader(type);
    const GLchar* text = source.data();
    const GLint length = static_cast<GLint>(source.size());
    gl.ShaderSource(shader, 1, &text, &length);
    gl.CompileShader(shader);
    if (auto log =
            failureLog(shader, GL_COMPILE_STATUS, gl.GetShaderiv, gl.GetShaderInfoLog, gl.DeleteShader)) {
        return makeError(ErrorCode::BackendError, "glCompileShader " + std::string(name) + ": " + *log);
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
    if (auto log =
            failureLog(program, GL_LINK_STATUS, gl.GetProgramiv, gl.GetProgramInfoLog, gl.DeleteProgram)) {
        return makeError(ErrorCode::BackendError, "glLinkProgram " + std::string(vertexName) + " + " +
                                                      std::string(fragmentName) + ": " + *log);
    }
    return program;
}

}  // namespace slabcast::viewer
