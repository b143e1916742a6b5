#pragma once
// The GL renderer: slab projections cast in a fragment shader (shaders/slab_project.frag), one
// fullscreen triangle per eye, on a GL 3.3 core context from EGL or OSMesa. Volumes live on the GPU
// as R16 unorm 3-D textures (hu + 32768, hardware trilinear, clamp to edge) from addVolume on.
// Where the mode allows it (mip without falloff, minip, mean) the cast writes HU into a small LRU of
// float projections. A window/level-only change windows the entry's host copy of the projection on
// the CPU (render/WindowMap.hpp); the cast that fills an entry is windowed either by the window pass
// (shaders/window_level.frag, same arithmetic) or on the host as well (WindowStage).
// Owns its context; one thread at a time (in practice the render thread, which should also create
// it: an EGL context current on one thread cannot be made current on another) calls it. It makes
// its context current when another GlRenderer's was (tracked per thread, since with EGL and OSMesa in
// one process neither API knows where the GL dispatch points); code that makes a context current
// behind its back must not then call it.
//
// Per render: the geometry in float64 on the CPU, then per eye one fullscreen triangle into a
// target of the image size and one glReadPixels (GL_PACK_ALIGNMENT 1). Cacheable modes cast HU into
// the cache entry's layer for the eye and then run the window pass; the others cast display counts
// directly. Parallax 0 casts the left eye only and copies it. Each cast runs the shader only over the
// screen rectangle the slab's box projects to (gl/SlabScreenRect.hpp) and clears the rest.

#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "render/ProjectionCache.hpp"
#include "render/Renderer.hpp"
#include "render/gl/GlContext.hpp"
#include "render/gl/GlFunctions.hpp"
#include "render/gl/GlProgram.hpp"

namespace slabcast::render::gl {

// How the volume is filtered between voxel centres.
enum class VolumeFilter {
    Auto,      // Hardware on Mesa's software rasterizers (float weights there), Manual elsewhere
    Hardware,  // the texture unit's GL_LINEAR: fast; GPUs quantise its weights to 8 bits
    Manual,    // 8 texelFetch and float32 weights in the shader: the reference's filter on any device
    Nearest,   // GL_NEAREST: the nearest voxel, no interpolation (a quality knob: slabcast-bench measures it)
};

// What each voxel of the resident volume texture holds (a quality knob; slabcast-bench measures each).
enum class TexturePrecision {
    Unorm16,     // GL_R16 of hu + 32768: exact for every CT value
    Half,        // GL_R16F of hu: 11 significant bits (steps of 0.5 HU at 1000 HU, 2 HU at 3000 HU)
    U8Windowed,  // GL_R8 of the windowed display value: half a GL_R16's memory and bandwidth, but
                 // every window change re-windows and re-uploads the volume, and mean averages
                 // display values, not HU
};

// Where a freshly cast HU projection is windowed (a cache hit is always windowed on the host).
enum class WindowStage {
    Auto,  // Host on Mesa's software rasterizers, Gpu elsewhere
    Gpu,   // the window pass (shaders/window_level.frag), then an 8- or 16-bit readback; the HU is
           // read back only at the entry's first window-only change
    Host,  // read the HU back at once and window it on the CPU: on llvmpipe the window pass costs
           // more than the 4-byte readback and the host map together
};

// A projection cache entry's payload: the 2-layer R32F texture the cast writes (left eye, right eye)
// and, once read back, its host copy (left eye rows, then right).
struct GlProjection {
    GLuint texture = 0;
    int width = 0;
    int height = 0;
    std::vector<float> hostHu;
    std::size_t bytes() const {
        return static_cast<std::size_t>(width) * height * 2 * sizeof(float) + hostHu.size() * sizeof(float);
    }
};

class GlRenderer final : public Renderer {
  public:
    // Takes a current context, loads the function table, compiles every shader variant.
    static proto::Result<std::unique_ptr<GlRenderer>> create(
        std::unique_ptr<GlContext> context, VolumeFilter filter = VolumeFilter::Auto,
        WindowStage window = WindowStage::Auto, TexturePrecision precision = TexturePrecision::Unorm16);
    ~GlRenderer() override;
    GlRenderer(const GlRenderer&) = delete;
    GlRenderer& operator=(const GlRenderer&) = delete;

    // e.g. "gl-egl (llvmpipe (LLVM 15.0.6, 256 bits), GL 4.5)".
    std::string name() const override { return mName; }
    proto::Result<int> addVolume(std::shared_ptr<const volume::Volume> volume) override;
    proto::Result<StereoPair> render(int volumeId, const proto::View& view, const RenderOptions& options,
                                     RenderStats* stats = nullptr) override;

    const GlContext& context() const { return *mContext; }
    std::string glRenderer() const { return mGlRenderer; }
    int max3dTextureSize() const { return mMax3dTextureSize; }
    bool manualFilter() const { return mManualFilter; }
    bool hostWindow() const { return mHostWindow; }
    bool nearestFilter() const { return mNearest; }
    TexturePrecision precision() const { return mPrecision; }

  private:
    struct ResidentVolume {
        std::shared_ptr<const volume::Volume> volume;
        GLuint texture = 0;
        std::optional<proto::View::Window> windowedAs;  // U8Windowed: the window the texture holds
        GLuint bricks =
            0;  // Unorm16: the brick skip's bounds (GlBrickBounds.hpp), made when first asked; 0: none
    };
    // Cast programs, by mode (mip, minip, mean) x weighted x HU output.
    struct CastProgram {
        GlProgram program;
        GLint volume, ray0, stepU, stepV, screen0, halfExtent, invExtent, plane0Z, dz, lastM, frontM, texToHu,
            weight0, log2Decay, window, scale, dims, brickSkip, bricks;
    };
    struct WindowProgram {
        GlProgram program;
        GLint projection, layer, window, scale;
    };

    explicit GlRenderer(std::unique_ptr<GlContext> context);
    proto::Result<void> init(VolumeFilter filter, WindowStage window, TexturePrecision precision);
    // U8Windowed: re-windows the volume's texture for `window` unless it holds it already.
    proto::Result<void> ensureWindowed(ResidentVolume& resident, const proto::View::Window& window);
    proto::Result<void> ensureCurrent();
    proto::Result<void> ensureDisplayTarget(int width, int height, int bits);
    proto::Result<GLuint> makeProjectionTexture(int width, int height);
    proto::Result<void> bindTarget(GLuint texture, int layer);
    // One eye into the bound target (HU when `hu`), only over the slab's screen rectangle
    // (SlabScreenRect.hpp); the rest of the target is cleared to "no sample".
    // bricks: the volume's brick bounds when the cast skips by them (mip and minip without falloff),
    // else 0.
    void cast(const CastProgram& program, GLuint volumeTexture, GLuint bricks, const proto::StereoGeometry& g,
              const proto::View& view, proto::Eye eye, bool hu);
    void windowPass(GLuint projection, int layer, const proto::View& view);
    void readDisplay(GreyImage& image);
    // Fills entry.hostHu from the entry's texture (its first `eyes` layers) unless it is filled.
    proto::Result<void> readProjection(GlProjection& entry, int eyes);
    // Deletes the textures of evicted cache entries and empties the list.
    void releaseProjections(std::vector<GlProjection>& evicted);
    proto::Result<void> checkGl(const std::string& what);
    void dropCache();

    std::unique_ptr<GlContext> mContext;
    GlFunctions mGl;
    std::string mName;
    std::string mGlRenderer;
    int mMax3dTextureSize = 0;
    int mMaxTextureSize = 0;
    bool mManualFilter = false;
    bool mHostWindow = false;
    bool mNearest = false;
    bool mScreenRect = true;
    TexturePrecision mPrecision = TexturePrecision::Unorm16;
    GLuint mVertexArray = 0;
    GLuint mFramebuffer = 0;
    std::vector<CastProgram> mCastPrograms;  // index: mode * 4 + weighted * 2 + hu
    std::optional<WindowProgram> mWindowProgram;

    GLuint mDisplayTexture = 0;  // R8 or R16, one eye, reused
    int mDisplayWidth = 0, mDisplayHeight = 0, mDisplayBits = 0;
    std::vector<uint8_t> mReadback8;

    std::map<int, ResidentVolume> mVolumes;
    ProjectionCache<GlProjection> mCache;
};

}  // namespace slabcast::render::gl
