#include "render/gl/GlRenderer.hpp"

#include "render/gl/GlBrickBounds.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <span>
#include <string>

#include "render/RenderChecks.hpp"
#include "render/WindowMap.hpp"
#include "render/gl/SlabScreenRect.hpp"
#include "slabcast_shaders.hpp"

namespace slabcast::render::gl {

using proto::ErrorCode;
using proto::Eye;
using proto::makeError;
using proto::ProjectionMode;

namespace {

// The context current on this thread as far as slabcast knows; with EGL and OSMesa in one process
// neither API can tell whether the GL dispatch points at its own context, so we track it here.
thread_local const GlContext* tCurrent = nullptr;

constexpr std::size_t CACHE_ENTRIES = 4;
constexpr std::size_t CACHE_BYTES = 256u << 20;
// What the cast writes where a pixel has no sample: slab_project.frag's NO_SAMPLE in HU targets, 0
// in display targets.
constexpr float NO_SAMPLE_HU = -1.0e30f;

// SLABCAST_GL_SCREEN_RECT=0 casts every pixel of the image (the measurement of the skip; read once,
// when the renderer is made).
bool screenRectFromEnvironment() {
    const char* env = std::getenv("SLABCAST_GL_SCREEN_RECT");
    return !(env && std::string(env) == "0");
}

// SLABCAST_GL_BRICK_SKIP=1 skips by the bricks where a render does not ask, =0 never (as the cpu
// backend's SLABCAST_CPU_BRICK_SKIP); read once a render.
std::optional<bool> brickSkipFromEnvironment() {
    const char* env = std::getenv("SLABCAST_GL_BRICK_SKIP");
    if (!env || !*env) {
        return std::nullopt;
    }
    return std::string(env) != "0";
}

int castIndex(ProjectionMode mode, bool weighted, bool hu) {
    return static_cast<int>(mode) * 4 + (weighted ? 2 : 0) + (hu ? 1 : 0);
}

const char* modeDefine(ProjectionMode mode) {
    switch (mode) {
        case ProjectionMode::Mip:
            return "0";
        case ProjectionMode::MinIp:
            return "1";
        case ProjectionMode::Mean:
            return "2";
    }
    return "0";
}

}  // namespace

GlRenderer::GlRenderer(std::unique_ptr<GlContext> context)
    : mContext(std::move(context)), mCache(CACHE_ENTRIES, CACHE_BYTES) {}

proto::Result<std::unique_ptr<GlRenderer>> GlRenderer::create(std::unique_ptr<GlContext> context,
                                                              VolumeFilter filter, WindowStage window,
                                                              TexturePrecision precision) {
    if (!context) {
        return makeError(ErrorCode::Internal, "GlRenderer::create: no context");
    }
    std::unique_ptr<GlRenderer> renderer(new GlRenderer(std::move(context)));
    if (auto r = renderer->init(filter, window, precision); !r) {
        return r.error();
    }
    return renderer;
}

proto::Result<void> GlRenderer::ensureCurrent() {
    if (tCurrent == mContext.get()) {
        return {};
    }
    if (auto r = mContext->makeCurrent(); !r) {
        return r;
    }
    tCurrent = mContext.get();
    return {};
}

void GlRenderer::releaseProjections(std::vector<GlProjection>& evicted) {
    std::vector<GLuint> textures;
    for (const GlProjection& p : evicted) {
        if (p.texture != 0) {
            textures.push_back(p.texture);
        }
    }
    if (!textures.empty()) {
        mGl.DeleteTextures(static_cast<GLsizei>(textures.size()), textures.data());
    }
    evicted.clear();
}

void GlRenderer::dropCache() {
    std::vector<GlProjection> evicted;
    mCache.clear(evicted);
    releaseProjections(evicted);
}

proto::Result<void> GlRenderer::checkGl(const std::string& what) {
    const GLenum e = mGl.GetError();
    if (e != GL_NO_ERROR) {
        // Drain the queue so that the next call starts clean.
        while (mGl.GetError() != GL_NO_ERROR) {
        }
        return makeError(ErrorCode::BackendError, what + ": " + glErrorName(e));
    }
    return {};
}

proto::Result<void> GlRenderer::init(VolumeFilter filter, WindowStage window, TexturePrecision precision) {
    tCurrent = nullptr;  // the context was just made current by its create(); record it
    if (auto r = ensureCurrent(); !r) {
        return r;
    }
    if (auto r = mGl.load(*mContext); !r) {
        return r;
    }
    auto str = [&](GLenum e) {
        const auto* s = reinterpret_cast<const char*>(mGl.GetString(e));
        return std::string(s ? s : "?");
    };
    mGlRenderer = str(GL_RENDERER);
    const std::string version = str(GL_VERSION);
    // llvmpipe and softpipe filter unorm16 textures with float weights (the accuracy bench shows at
    // most one count against the reference); GPU texture units use 8-bit weights, which is visible in
    // narrow windows, so there the shader filters by hand.
    const bool software = mGlRenderer.find("llvmpipe") != std::string::npos ||
                          mGlRenderer.find("softpipe") != std::string::npos;
    mManualFilter = filter == VolumeFilter::Manual || (filter == VolumeFilter::Auto && !software);
    mNearest = filter == VolumeFilter::Nearest;
    mPrecision = precision;
    // On llvmpipe the window pass costs about 1.2 ms an eye at 512 x 512, the R32F readback and the
    // host map about 0.3 ms together; a GPU's window pass is nearly free and its readback is not.
    mHostWindow = window == WindowStage::Host || (window == WindowStage::Auto && software);
    mScreenRect = screenRectFromEnvironment();
    mName = "gl-" + mContext->apiName() + " (" + mGlRenderer + ", GL " +
            version.substr(0, version.find(' ')) + (mManualFilter ? ", manual filter" : "") +
            (mNearest ? ", nearest filter" : "") +
            (precision == TexturePrecision::Half         ? ", half-float volume"
             : precision == TexturePrecision::U8Windowed ? ", 8-bit windowed volume"
                                                         : "") +
            (mHostWindow ? ", host window" : "") + ")";
    GLint major = 0, minor = 0;
    mGl.GetIntegerv(GL_MAJOR_VERSION, &major);
    mGl.GetIntegerv(GL_MINOR_VERSION, &minor);
    if (major * 10 + minor < 33) {
        return makeError(ErrorCode::BackendError,
                         mContext->apiName() + ": GL " + version + " is older than 3.3");
    }
    mGl.GetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &mMax3dTextureSize);
    mGl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &mMaxTextureSize);
    GLint viewport[2] = {0, 0};
    mGl.GetIntegerv(GL_MAX_VIEWPORT_DIMS, viewport);
    mMaxTextureSize = std::min({mMaxTextureSize, viewport[0], viewport[1]});

    mGl.GenVertexArrays(1, &mVertexArray);
    mGl.BindVertexArray(mVertexArray);
    mGl.GenFramebuffers(1, &mFramebuffer);
    mGl.BindFramebuffer(GL_FRAMEBUFFER, mFramebuffer);
    mGl.Disable(GL_DEPTH_TEST);
    mGl.Disable(GL_BLEND);
    mGl.Disable(GL_DITHER);  // dithering may perturb the unorm conversion
    mGl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    mGl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);

    const ShaderSource vs{"fullscreen.vert", shaders::fullscreen_vert};
    const ShaderSource castFs{"slab_project.frag", shaders::slab_project_frag};
    mCastPrograms.resize(12);
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
        for (bool weighted : {false, true}) {
            for (bool hu : {false, true}) {
                if ((mode == ProjectionMode::MinIp && weighted) ||
                    (mode == ProjectionMode::Mip && weighted && hu)) {
                    continue;  // minip ignores weights; weighted mip cannot be re-windowed
                }
                const std::string defines = std::string("#define MODE ") + modeDefine(mode) +
                                            "\n#define WEIGHTED " + (weighted ? "1" : "0") +
                                            "\n#define OUTPUT_HU " + (hu ? "1" : "0") +
                                            "\n#define MANUAL_FILTER " + (mManualFilter ? "1" : "0") + "\n";
                auto program = GlProgram::build(mGl, vs, castFs, defines);
                if (!program) {
                    return program.error();
                }
                CastProgram& c = mCastPrograms[static_cast<std::size_t>(castIndex(mode, weighted, hu))];
                c.program = std::move(*program);
                const GlProgram& p = c.program;
                c.volume = p.uniform("uVolume");
                c.ray0 = p.uniform("uRay0");
                c.stepU = p.uniform("uStepU");
                c.stepV = p.uniform("uStepV");
                c.screen0 = p.uniform("uScreen0");
                c.halfExtent = p.uniform("uHalfExtent");
                c.invExtent = p.uniform("uInvExtent");
                c.plane0Z = p.uniform("uPlane0Z");
                c.dz = p.uniform("uDz");
                c.lastM = p.uniform("uLastM");
                c.frontM = p.uniform("uFrontM");
                c.texToHu = p.uniform("uTexToHu");
                c.weight0 = p.uniform("uWeight0");
                c.log2Decay = p.uniform("uLog2Decay");
                c.window = p.uniform("uWindow");
                c.scale = p.uniform("uScale");
                c.dims = p.uniform("uDims");
                c.brickSkip = p.uniform("uBrickSkip");
                c.bricks = p.uniform("uBricks");
            }
        }
    }
    auto windowProgram = GlProgram::build(mGl, vs, {"window_level.frag", shaders::window_level_frag}, "");
    if (!windowProgram) {
        return windowProgram.error();
    }
    mWindowProgram.emplace();
    mWindowProgram->program = std::move(*windowProgram);
    mWindowProgram->projection = mWindowProgram->program.uniform("uProjection");
    mWindowProgram->layer = mWindowProgram->program.uniform("uLayer");
    mWindowProgram->window = mWindowProgram->program.uniform("uWindow");
    mWindowProgram->scale = mWindowProgram->program.uniform("uScale");
    return checkGl(mContext->apiName() + ": GL set-up");
}

GlRenderer::~GlRenderer() {
    if (!mContext || mGl.GetError == nullptr || !ensureCurrent()) {
        return;
    }
    std::vector<GlProjection> evicted;
    mCache.clear(evicted);
    std::vector<GLuint> textures;
    for (const GlProjection& p : evicted) {
        if (p.texture != 0) {
            textures.push_back(p.texture);
        }
    }
    for (const auto& [id, v] : mVolumes) {
        textures.push_back(v.texture);
        if (v.bricks != 0) {
            textures.push_back(v.bricks);
        }
    }
    if (mDisplayTexture) {
        textures.push_back(mDisplayTexture);
    }
    if (!textures.empty()) {
        mGl.DeleteTextures(static_cast<GLsizei>(textures.size()), textures.data());
    }
    mCastPrograms.clear();
    mWindowProgram.reset();
    mGl.DeleteFramebuffers(1, &mFramebuffer);
    mGl.DeleteVertexArrays(1, &mVertexArray);
    mGl.Finish();
    tCurrent = nullptr;
}

proto::Result<int> GlRenderer::addVolume(std::shared_ptr<const volume::Volume> volume) {
    if (!volume || volume->voxelCount() == 0 || volume->hu.size() != volume->voxelCount()) {
        return makeError(ErrorCode::CorruptData, "gl renderer: empty or inconsistent volume");
    }
    for (const auto& [id, v] : mVolumes) {
        if (v.volume == volume) {
            return id;
        }
    }
    const glm::ivec3 dims = volume->dims;
    if (std::max({dims.x, dims.y, dims.z}) > mMax3dTextureSize) {
        return makeError(ErrorCode::TooLarge, "gl renderer: volume " + std::to_string(dims.x) + "x" +
                                                  std::to_string(dims.y) + "x" + std::to_string(dims.z) +
                                                  " exceeds GL_MAX_3D_TEXTURE_SIZE " +
                                                  std::to_string(mMax3dTextureSize) + " of " + mGlRenderer);
    }
    if (auto r = ensureCurrent(); !r) {
        return r.error();
    }
    GLuint texture = 0;
    mGl.GenTextures(1, &texture);
    mGl.ActiveTexture(GL_TEXTURE0);
    mGl.BindTexture(GL_TEXTURE_3D, texture);
    const GLint filter = mNearest ? GL_NEAREST : GL_LINEAR;
    mGl.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, filter);
    mGl.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, filter);
    mGl.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    mGl.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    mGl.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_WRAP_R, GL_CLAMP_TO_EDGE);
    mGl.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_BASE_LEVEL, 0);
    mGl.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAX_LEVEL, 0);
    std::string format;
    if (mPrecision == TexturePrecision::Unorm16) {
        // R16 unorm of hu + 32768: texel t gives hu = t * 65535 - 32768 exactly, and the hardware filters it.
        std::vector<uint16_t> texels(volume->hu.size());
        std::transform(volume->hu.begin(), volume->hu.end(), texels.begin(),
                       [](int16_t hu) { return static_cast<uint16_t>(static_cast<int>(hu) + 32768); });
        format = "GL_R16";
        mGl.TexImage3D(GL_TEXTURE_3D, 0, GL_R16, dims.x, dims.y, dims.z, 0, GL_RED, GL_UNSIGNED_SHORT,
                       texels.data());
    } else if (mPrecision == TexturePrecision::Half) {
        // The driver rounds each float HU to half.
        std::vector<float> texels(volume->hu.begin(), volume->hu.end());
        format = "GL_R16F";
        mGl.TexImage3D(GL_TEXTURE_3D, 0, GL_R16F, dims.x, dims.y, dims.z, 0, GL_RED, GL_FLOAT, texels.data());
    } else {
        // Storage only; ensureWindowed fills it at the first render, for that render's window.
        format = "GL_R8";
        mGl.TexImage3D(GL_TEXTURE_3D, 0, GL_R8, dims.x, dims.y, dims.z, 0, GL_RED, GL_UNSIGNED_BYTE, nullptr);
    }
    if (auto r = checkGl("glTexImage3D(" + format + ", " + std::to_string(dims.x) + "x" +
                         std::to_string(dims.y) + "x" + std::to_string(dims.z) + ")");
        !r) {
        mGl.DeleteTextures(1, &texture);
        return r.error();
    }
    const int id = mVolumes.empty() ? 1 : mVolumes.rbegin()->first + 1;
    mVolumes[id] = ResidentVolume{std::move(volume), texture, std::nullopt, 0};
    return id;
}

proto::Result<void> GlRenderer::bindTarget(GLuint texture, int layer) {
    if (layer < 0) {
        mGl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture, 0);
    } else {
        mGl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, texture, 0, layer);
    }
    const GLenum status = mGl.CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
        return makeError(
            ErrorCode::BackendError, "glCheckFramebufferStatus: 0x" + [&] {
                char buf[16];
                std::snprintf(buf, sizeof buf, "%04X", status);
                return std::string(buf);
            }());
    }
    return {};
}

proto::Result<void> GlRenderer::ensureDisplayTarget(int width, int height, int bits) {
    if (mDisplayTexture && mDisplayWidth == width && mDisplayHeight == height && mDisplayBits == bits) {
        return {};
    }
    if (!mDisplayTexture) {
        mGl.GenTextures(1, &mDisplayTexture);
    }
    mGl.BindTexture(GL_TEXTURE_2D, mDisplayTexture);
    mGl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    mGl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    mGl.TexImage2D(GL_TEXTURE_2D, 0, bits == 16 ? GL_R16 : GL_R8, width, height, 0, GL_RED,
                   bits == 16 ? GL_UNSIGNED_SHORT : GL_UNSIGNED_BYTE, nullptr);
    if (auto r = checkGl("glTexImage2D(display target " + std::to_string(width) + "x" +
                         std::to_string(height) + ")");
        !r) {
        mGl.DeleteTextures(1, &mDisplayTexture);
        mDisplayTexture = 0;
        return r;
    }
    mDisplayWidth = width;
    mDisplayHeight = height;
    mDisplayBits = bits;
    return {};
}

proto::Result<GLuint> GlRenderer::makeProjectionTexture(int width, int height) {
    GLuint texture = 0;
    mGl.GenTextures(1, &texture);
    mGl.BindTexture(GL_TEXTURE_2D_ARRAY, texture);
    mGl.TexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    mGl.TexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    mGl.TexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_R32F, width, height, 2, 0, GL_RED, GL_FLOAT, nullptr);
    if (auto r = checkGl("glTexImage3D(projection cache " + std::to_string(width) + "x" +
                         std::to_string(height) + "x2 GL_R32F)");
        !r) {
        mGl.DeleteTextures(1, &texture);
        return r.error();
    }
    return texture;
}

void GlRenderer::cast(const CastProgram& c, GLuint volumeTexture, GLuint bricks,
                      const proto::StereoGeometry& g, const proto::View& view, Eye eye, bool hu) {
    const proto::EyeRays& rays = g.eye(eye);
    const proto::SlabPlanes& planes = g.planes;
    const glm::dvec3 half = g.volume.extentMm() * 0.5;
    const glm::dvec3 invExtent = 1.0 / g.volume.extentMm();
    // Everything in float64 here; the shader gets values relative to the eye so that float keeps
    // the precision where it matters.
    const glm::dvec3 ray0 = rays.pixelOriginMm - rays.eyeMm;
    const int first = planes.empty() ? 0 : planes.firstInside;
    const double lastM = planes.empty() ? -1.0 : planes.lastInside - planes.firstInside;
    const double zeta0 = planes.planeZMm(first) - rays.eyeMm.z;
    // zeta_m = zeta0 + m dz changes sign at m = -zeta0 / dz: the first m strictly in front of an eye
    // looking up z, and the last one for an eye looking down.
    const double cross = std::clamp(-zeta0 / planes.stepMm, -1e7, 1e7);
    const double frontLo = std::floor(cross) + 1, frontHi = std::ceil(cross) - 1;
    const double ln2 = std::log(2.0);

    mGl.UseProgram(c.program.id());
    mGl.Uniform1i(c.volume, 0);
    mGl.Uniform3f(c.ray0, float(ray0.x), float(ray0.y), float(ray0.z));
    mGl.Uniform3f(c.stepU, float(rays.pixelStepUMm.x), float(rays.pixelStepUMm.y),
                  float(rays.pixelStepUMm.z));
    mGl.Uniform3f(c.stepV, float(rays.pixelStepVMm.x), float(rays.pixelStepVMm.y),
                  float(rays.pixelStepVMm.z));
    mGl.Uniform3f(c.screen0, float(rays.pixelOriginMm.x), float(rays.pixelOriginMm.y),
                  float(rays.pixelOriginMm.z));
    mGl.Uniform3f(c.halfExtent, float(half.x), float(half.y), float(half.z));
    mGl.Uniform3f(c.invExtent, float(invExtent.x), float(invExtent.y), float(invExtent.z));
    mGl.Uniform1f(c.plane0Z, float(planes.planeZMm(first)));
    mGl.Uniform1f(c.dz, float(planes.stepMm));
    mGl.Uniform1f(c.lastM, float(lastM));
    mGl.Uniform2f(c.frontM, float(frontLo), float(frontHi));
    // hu = t * x + y: R16's unorm texel back to HU; R16F holds HU, R8 the display value itself.
    if (mPrecision == TexturePrecision::Unorm16) {
        mGl.Uniform2f(c.texToHu, 65535.0f, -32768.0f);
    } else {
        mGl.Uniform2f(c.texToHu, 1.0f, 0.0f);
    }
    mGl.Uniform1f(c.weight0, float(-planes.falloffPerPlane * (first + 0.5) / ln2));
    mGl.Uniform1f(c.log2Decay, float(-planes.falloffPerPlane / ln2));
    mGl.Uniform2f(c.window, float(view.window.level), float(1.0 / view.window.width));
    mGl.Uniform1f(c.scale, view.image.bits == 16 ? 65535.0f : 255.0f);
    mGl.Uniform3f(c.dims, float(g.volume.dims.x), float(g.volume.dims.y), float(g.volume.dims.z));
    mGl.Uniform1i(c.brickSkip, bricks != 0 ? 1 : 0);
    mGl.Uniform1i(c.bricks, 2);
    if (bricks != 0) {
        mGl.ActiveTexture(GL_TEXTURE2);
        mGl.BindTexture(GL_TEXTURE_3D, bricks);
    }
    mGl.ActiveTexture(GL_TEXTURE0);
    mGl.BindTexture(GL_TEXTURE_3D, volumeTexture);
    mGl.Viewport(0, 0, view.image.width, view.image.height);
    const PixelRect rect = mScreenRect ? slabScreenRect(g, eye, view.image.width, view.image.height)
                                       : PixelRect{0, 0, view.image.width, view.image.height};
    if (rect.pixels() == static_cast<long long>(view.image.width) * view.image.height) {
        mGl.DrawArrays(GL_TRIANGLES, 0, 3);
        return;
    }
    // Pixels outside the slab's screen rectangle sample nothing: clear them to what the shader would
    // write there, and run it only inside.
    const float outside[4] = {hu ? NO_SAMPLE_HU : 0.0f, 0.0f, 0.0f, 1.0f};
    mGl.ClearBufferfv(GL_COLOR, 0, outside);
    if (rect.empty()) {
        return;
    }
    mGl.Enable(GL_SCISSOR_TEST);
    mGl.Scissor(rect.x0, rect.y0, rect.x1 - rect.x0, rect.y1 - rect.y0);
    mGl.DrawArrays(GL_TRIANGLES, 0, 3);
    mGl.Disable(GL_SCISSOR_TEST);
}

void GlRenderer::windowPass(GLuint projection, int layer, const proto::View& view) {
    const WindowProgram& w = *mWindowProgram;
    mGl.UseProgram(w.program.id());
    mGl.Uniform1i(w.projection, 1);
    mGl.Uniform1i(w.layer, layer);
    mGl.Uniform2f(w.window, float(view.window.level), float(1.0 / view.window.width));
    mGl.Uniform1f(w.scale, view.image.bits == 16 ? 65535.0f : 255.0f);
    mGl.ActiveTexture(GL_TEXTURE1);
    mGl.BindTexture(GL_TEXTURE_2D_ARRAY, projection);
    mGl.Viewport(0, 0, view.image.width, view.image.height);
    mGl.DrawArrays(GL_TRIANGLES, 0, 3);
}

void GlRenderer::readDisplay(GreyImage& image) {
    const std::size_t n = static_cast<std::size_t>(image.width) * image.height;
    mGl.ReadBuffer(GL_COLOR_ATTACHMENT0);
    if (image.bits == 16) {
        image.pixels.resize(n);
        mGl.ReadPixels(0, 0, image.width, image.height, GL_RED, GL_UNSIGNED_SHORT, image.pixels.data());
        return;
    }
    mReadback8.resize(n);
    mGl.ReadPixels(0, 0, image.width, image.height, GL_RED, GL_UNSIGNED_BYTE, mReadback8.data());
    image.pixels.assign(mReadback8.begin(), mReadback8.end());  // widened; no zero fill first
}

proto::Result<void> GlRenderer::readProjection(GlProjection& entry, int eyes) {
    const std::size_t n = static_cast<std::size_t>(entry.width) * entry.height;
    if (entry.hostHu.size() == n * static_cast<std::size_t>(eyes)) {
        return {};
    }
    entry.hostHu.resize(n * static_cast<std::size_t>(eyes));
    for (int e = 0; e < eyes; ++e) {
        if (auto r = bindTarget(entry.texture, e); !r) {
            entry.hostHu.clear();
            return r;
        }
        mGl.ReadBuffer(GL_COLOR_ATTACHMENT0);
        mGl.ReadPixels(0, 0, entry.width, entry.height, GL_RED, GL_FLOAT,
                       entry.hostHu.data() + static_cast<std::size_t>(e) * n);
    }
    if (auto r = checkGl(mContext->apiName() + ": reading back the projection"); !r) {
        entry.hostHu.clear();
        return r;
    }
    return {};
}

proto::Result<void> GlRenderer::ensureWindowed(ResidentVolume& resident, const proto::View::Window& window) {
    if (resident.windowedAs && resident.windowedAs->level == window.level &&
        resident.windowedAs->width == window.width) {
        return {};
    }
    // The display value of each voxel, as window_level.frag computes it from HU, in 8 bits.
    const auto& hu = resident.volume->hu;
    std::vector<uint8_t> texels(hu.size());
    const float level = static_cast<float>(window.level), invWidth = static_cast<float>(1.0 / window.width);
    for (std::size_t i = 0; i < hu.size(); ++i) {
        const float g = std::clamp((static_cast<float>(hu[i]) - level) * invWidth + 0.5f, 0.0f, 1.0f);
        texels[i] = static_cast<uint8_t>(std::lround(g * 255.0f));
    }
    const glm::ivec3 dims = resident.volume->dims;
    mGl.ActiveTexture(GL_TEXTURE0);
    mGl.BindTexture(GL_TEXTURE_3D, resident.texture);
    mGl.TexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, 0, dims.x, dims.y, dims.z, GL_RED, GL_UNSIGNED_BYTE,
                      texels.data());
    if (auto r = checkGl("glTexSubImage3D(GL_R8 windowed volume)"); !r) {
        resident.windowedAs.reset();
        return r;
    }
    resident.windowedAs = window;
    // Cached projections were cast from the old window's display values.
    dropCache();
    return {};
}

proto::Result<StereoPair> GlRenderer::render(int volumeId, const proto::View& viewAsked,
                                             const RenderOptions& options, RenderStats* stats) {
    const auto it = mVolumes.find(volumeId);
    if (it == mVolumes.end()) {
        return makeError(ErrorCode::UnknownVolume,
                         "gl renderer: no volume with id " + std::to_string(volumeId));
    }
    auto geometry = checkedGeometry("gl renderer", viewAsked, it->second.volume->shape(), mMaxTextureSize,
                                    " of " + mGlRenderer);
    if (!geometry) {
        return geometry.error();
    }
    const proto::StereoGeometry& g = *geometry;
    const int w = viewAsked.image.width, h = viewAsked.image.height;
    if (auto r = ensureCurrent(); !r) {
        return r.error();
    }
    // U8Windowed: the texture holds display values, so everything after it runs with the window that
    // maps a display value to itself ((v - 0.5) / 1 + 0.5).
    proto::View windowedView;
    if (mPrecision == TexturePrecision::U8Windowed) {
        if (auto r = ensureWindowed(it->second, viewAsked.window); !r) {
            return r.error();
        }
        windowedView = viewAsked;
        windowedView.window = {0.5, 1.0};
    }
    const proto::View& view = mPrecision == TexturePrecision::U8Windowed ? windowedView : viewAsked;
    if (auto r = ensureDisplayTarget(w, h, view.image.bits); !r) {
        return r.error();
    }
    const int eyes = g.monoscopic ? 1 : 2;
    const bool useCache =
        options.useProjectionCache && projectionCacheable(view.mode, g.planes.falloffPerPlane);
    const bool weighted = g.planes.falloffPerPlane != 0.0 && view.mode != ProjectionMode::MinIp;
    // The brick skip: exact, so an accurate and cacheable render may use it (mip and minip without
    // falloff, on the R16 volume's bounds).
    const bool skip = brickSkipFromEnvironment().value_or(options.brickSkip) && !weighted &&
                      view.mode != ProjectionMode::Mean && mPrecision == TexturePrecision::Unorm16;
    if (skip && it->second.bricks == 0) {
        // Made at the first render that skips (a pass over the volume, so not at every load).
        auto made = uploadBrickBounds(mGl, *it->second.volume);
        if (!made) {
            return made.error();
        }
        it->second.bricks = *made;
    }
    const GLuint bricks = skip ? it->second.bricks : 0;
    bool fromCache = false;

    StereoPair pair;
    GreyImage* images[2] = {&pair.left, &pair.right};
    for (GreyImage* img : images) {
        img->width = w;
        img->height = h;
        img->bits = view.image.bits;
    }
    if (useCache) {
        const ProjectionKey key = ProjectionKey::of(volumeId, view);
        auto* cached = mCache.find(key);
        fromCache = cached != nullptr;
        if (!cached) {
            std::vector<GlProjection> evicted;
            cached = &mCache.insert(key, GlProjection{0, w, h, {}}, evicted);
            // An evicted texture of the same size is reused; the others are deleted.
            for (GlProjection& old : evicted) {
                if (cached->payload.texture == 0 && old.width == w && old.height == h) {
                    cached->payload.texture = old.texture;
                    old.texture = 0;
                }
            }
            releaseProjections(evicted);
        }
        GlProjection* entry = &cached->payload;
        if (!fromCache) {
            if (entry->texture == 0) {
                auto texture = makeProjectionTexture(w, h);
                if (!texture) {
                    dropCache();
                    return texture.error();
                }
                entry->texture = *texture;
            }
            const CastProgram& c =
                mCastPrograms[static_cast<std::size_t>(castIndex(view.mode, weighted, true))];
            for (int e = 0; e < eyes; ++e) {
                if (auto r = bindTarget(entry->texture, e); !r) {
                    dropCache();  // the new entry holds no projection
                    return r.error();
                }
                cast(c, it->second.texture, bricks, g, view, static_cast<Eye>(e), true);
            }
        }
        if (fromCache || mHostWindow) {
            // A window-only change (or a fresh cast, with the host window stage): window the host
            // copy of the projection, reading it back first if it is not there yet.
            if (auto r = readProjection(*entry, eyes); !r) {
                return r.error();
            }
            const std::size_t n = static_cast<std::size_t>(w) * h;
            for (int e = 0; e < eyes; ++e) {
                images[e]->pixels.resize(n);
                windowMap(std::span<const float>(entry->hostHu).subspan(static_cast<std::size_t>(e) * n, n),
                          view.window, view.image.bits, images[e]->pixels);
            }
        } else {
            if (auto r = bindTarget(mDisplayTexture, -1); !r) {
                return r.error();
            }
            for (int e = 0; e < eyes; ++e) {
                windowPass(entry->texture, e, view);
                readDisplay(*images[e]);
            }
        }
    } else {
        if (auto r = bindTarget(mDisplayTexture, -1); !r) {
            return r.error();
        }
        const CastProgram& c = mCastPrograms[static_cast<std::size_t>(castIndex(view.mode, weighted, false))];
        for (int e = 0; e < eyes; ++e) {
            cast(c, it->second.texture, bricks, g, view, static_cast<Eye>(e), false);
            readDisplay(*images[e]);
        }
    }
    if (auto r = checkGl(mContext->apiName() + ": render"); !r) {
        dropCache();  // a failed cast may have left an entry with no projection in it
        return r.error();
    }
    finishPair(g, fromCache, pair, stats);
    return pair;
}

}  // namespace slabcast::render::gl
