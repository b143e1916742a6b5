#pragma once
// The GL function table: every GL entry point slabcast uses, loaded through the active context's
// GetProcAddress (eglGetProcAddress or OSMesaGetProcAddress). Nothing in slabcast calls gl* directly:
// with libOSMesa and libEGL in one process, a directly linked gl* would dispatch through whichever
// library the linker picked, which silently breaks the other backend. Filled once per context by the
// thread that owns it; read only by that thread.

#include <GL/glcorearb.h>

#include <string>

#include "render/gl/GlContext.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::render::gl {

// X(type, name): the PFN typedef from glcorearb.h and the function's name without the gl prefix.
#define SLABCAST_GL_FUNCTIONS(X)                                 \
    X(PFNGLGETERRORPROC, GetError)                               \
    X(PFNGLGETSTRINGPROC, GetString)                             \
    X(PFNGLGETINTEGERVPROC, GetIntegerv)                         \
    X(PFNGLPIXELSTOREIPROC, PixelStorei)                         \
    X(PFNGLVIEWPORTPROC, Viewport)                               \
    X(PFNGLDISABLEPROC, Disable)                                 \
    X(PFNGLENABLEPROC, Enable)                                   \
    X(PFNGLSCISSORPROC, Scissor)                                 \
    X(PFNGLCLEARBUFFERFVPROC, ClearBufferfv)                     \
    X(PFNGLFINISHPROC, Finish)                                   \
    X(PFNGLGENTEXTURESPROC, GenTextures)                         \
    X(PFNGLDELETETEXTURESPROC, DeleteTextures)                   \
    X(PFNGLBINDTEXTUREPROC, BindTexture)                         \
    X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                     \
    X(PFNGLTEXPARAMETERIPROC, TexParameteri)                     \
    X(PFNGLTEXIMAGE2DPROC, TexImage2D)                           \
    X(PFNGLTEXIMAGE3DPROC, TexImage3D)                           \
    X(PFNGLTEXSUBIMAGE3DPROC, TexSubImage3D)                     \
    X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                 \
    X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)           \
    X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                 \
    X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)       \
    X(PFNGLFRAMEBUFFERTEXTURELAYERPROC, FramebufferTextureLayer) \
    X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)   \
    X(PFNGLDRAWBUFFERSPROC, DrawBuffers)                         \
    X(PFNGLREADBUFFERPROC, ReadBuffer)                           \
    X(PFNGLREADPIXELSPROC, ReadPixels)                           \
    X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                 \
    X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)           \
    X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                 \
    X(PFNGLDRAWARRAYSPROC, DrawArrays)                           \
    X(PFNGLCREATESHADERPROC, CreateShader)                       \
    X(PFNGLDELETESHADERPROC, DeleteShader)                       \
    X(PFNGLSHADERSOURCEPROC, ShaderSource)                       \
    X(PFNGLCOMPILESHADERPROC, CompileShader)                     \
    X(PFNGLGETSHADERIVPROC, GetShaderiv)                         \
    X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)               \
    X(PFNGLCREATEPROGRAMPROC, CreateProgram)                     \
    X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                     \
    X(PFNGLATTACHSHADERPROC, AttachShader)                       \
    X(PFNGLLINKPROGRAMPROC, LinkProgram)                         \
    X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                       \
    X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)             \
    X(PFNGLUSEPROGRAMPROC, UseProgram)                           \
    X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)           \
    X(PFNGLUNIFORM1IPROC, Uniform1i)                             \
    X(PFNGLUNIFORM2IPROC, Uniform2i)                             \
    X(PFNGLUNIFORM1FPROC, Uniform1f)                             \
    X(PFNGLUNIFORM2FPROC, Uniform2f)                             \
    X(PFNGLUNIFORM3FPROC, Uniform3f)

struct GlFunctions {
#define SLABCAST_GL_MEMBER(type, name) type name = nullptr;
    SLABCAST_GL_FUNCTIONS(SLABCAST_GL_MEMBER)
#undef SLABCAST_GL_MEMBER

    // Loads every entry point through the context (which must be current); the error names the
    // first one missing.
    proto::Result<void> load(const GlContext& context);
};

// "GL_INVALID_VALUE" etc. for a glGetError code.
std::string glErrorName(GLenum code);

}  // namespace slabcast::render::gl
