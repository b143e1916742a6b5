#include "render/gl/GlProgram.hpp"

#include <utility>
#include <vector>

namespace slabcast::render::gl {

namespace {

std::string withDefines(std::string_view text, const std::string& defines) {
    std::string s(text);
    const std::size_t versionEnd = s.rfind("#version", 0) == 0 ? s.find('\n') : std::string::npos;
    if (versionEnd == std::string::npos) {
        return defines + s;
    }
    s.insert(versionEnd + 1, defines);
    return s;
}

proto::Result<GLuint> compile(const GlFunctions& gl, GLenum stage, const ShaderSource& src,
                              const std::string& defines) {
    const std::string text = withDefines(src.text, defines);
    const GLuint shader = gl.CreateShader(stage);
    if (shader == 0) {
        return proto::makeError(
            proto::ErrorCode::BackendError,
            "glCreateShader(" + std::string(src.fileName) + "): " + glErrorName(gl.GetError()));
    }
    const char* ptr = text.c_str();
    const GLint len = static_cast<GLint>(text.size());
    gl.ShaderSource(shader, 1, &ptr, &len);
    gl.CompileShader(shader);
    GLint ok = GL_FALSE;
    gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (ok != GL_TRUE) {
        GLint logLen = 0;
        gl.GetShaderiv(shader, GL_INFO_LOG_LENGTH, &logLen);
        std::vector<char> log(static_cast<std::size_t>(std::max(logLen, 1)), '\0');
        gl.GetShaderInfoLog(shader, static_cast<GLsizei>(log.size()), nullptr, log.data());
        gl.DeleteShader(shader);
        return proto::makeError(
            proto::ErrorCode::BackendError,
            "glCompileShader(" + std::string(src.fileName) + "): " + std::string(log.data()));
    }
    return shader;
}

}  // namespace

GlProgram::GlProgram(GlProgram&& other) noexcept : mGl(other.mGl), mId(std::exchange(other.mId, 0)) {}

GlProgram& GlProgram::operator=(GlProgram&& other) noexcept {
    if (this != &other) {
        if (mId) {
            mGl->DeleteProgram(mId);
        }
        mGl = other.mGl;
        mId = std::exchange(other.mId, 0);
    }
    return *this;
}

GlProgram::~GlProgram() {
    if (mId) {
        mGl->DeleteProgram(mId);
    }
}

proto::Result<GlProgram> GlProgram::build(const GlFunctions& gl, const ShaderSource& vertex,
                                          const ShaderSource& fragment, const std::string& defines) {
    auto vs = compile(gl, GL_VERTEX_SHADER, vertex, defines);
    if (!vs) {
        return vs.error();
    }
    auto fs = compile(gl, GL_FRAGMENT_SHADER, fragment, defines);
    if (!fs) {
        gl.DeleteShader(*vs);
        return fs.error();
    }
    GlProgram program;
    program.mGl = &gl;
    program.mId = gl.CreateProgram();
    gl.AttachShader(program.mId, *vs);
    gl.AttachShader(program.mId, *fs);
    gl.LinkProgram(program.mId);
    // Flagged for deletion; they go when the program does.
    gl.DeleteShader(*vs);
    gl.DeleteShader(*fs);
    GLint ok = GL_FALSE;
    gl.GetProgramiv(program.mId, GL_LINK_STATUS, &ok);
    if (ok != GL_TRUE) {
        GLint logLen = 0;
        gl.GetProgramiv(program.mId, GL_INFO_LOG_LENGTH, &logLen);
        std::vector<char> log(static_cast<std::size_t>(std::max(logLen, 1)), '\0');
        gl.GetProgramInfoLog(program.mId, static_cast<GLsizei>(log.size()), nullptr, log.data());
        return proto::makeError(proto::ErrorCode::BackendError,
                                "glLinkProgram(" + std::string(vertex.fileName) + " + " +
                                    std::string(fragment.fileName) + "): " + std::string(log.data()));
    }
    return program;
}

}  // namespace slabcast::render::gl
