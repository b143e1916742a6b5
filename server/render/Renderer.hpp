#pragma once
// The one interface every renderer implements (the float64 reference, GL through EGL or OSMesa, and
// later a SIMD CPU renderer). A renderer is owned and called by one thread at a time (for GL: the
// thread that owns its context). Volumes are made resident once with addVolume and stay resident;
// render() turns a view of a resident volume into a stereo pair.

#include <memory>
#include <string>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"
#include "slabcast/proto/View.hpp"
#include "volume/Volume.hpp"

namespace slabcast::render {

// Renderers produce the payload library's images, and name them without the namespace throughout.
using payload::GreyImage;
using payload::StereoPair;

struct RenderOptions {
    // Reuse a cached HU projection when only the window changed (mip/minip with no falloff, mean always).
    // Benchmarks turn it off to measure full casts.
    bool useProjectionCache = true;
    // Adaptive image-space refinement (QualitySetting's refine knob), for the cpu backend: cast every
    // refineScale-th pixel of each row and column, then cast exactly only the pixels whose coarse
    // neighbours' display values differ by more than refineCounts 8-bit counts, and interpolate the
    // rest bilinearly; the image stays the view's size. Decided after the window, so a refined render
    // bypasses the projection cache. refineCounts 0 (or refineScale 1): off. Backends without it (gl,
    // reference) ignore it and render the view accurately.
    int refineScale = 1;
    int refineCounts = 0;
    bool refines() const { return refineCounts > 0 && refineScale > 1; }
    // Slice knots (QualitySetting's "k", cpu/SliceKnots.hpp), for the cpu backend: each slice the slab
    // reads is sampled once and its planes are reconstructed from those samples, exactly for rays that
    // do not drift between slices. mip, minip and mean; mip with falloff and the other backends render
    // the view's planes. Bypasses the projection cache, so an accurate render never gets a knot
    // projection.
    bool slicePlanes = false;
    // The knots' bound on drift: a render whose rays move sideways more than this many voxels between
    // two slices (cpu/SliceKnots.hpp's sliceDriftVoxels) casts its planes instead, since the knots'
    // error grows with the drift. Measured on the phantom in the quality bench's views (512x512 mip,
    // N = 9 and 45, lung, mediastinum and bone windows, left eyes, knots against planes): straight
    // (1.13 voxels at the perspective's corners) 0.57 to 0.67 counts, 40.9 to 41.2 dB; rotated 3
    // degrees (1.27) 39.2 to 40.8 dB; 5 to 6 degrees (1.48) 38.7 to 40.3 dB; 10 degrees (1.8 to 1.9)
    // 36 to 38 dB; the bench's rotated view (20, 30 degrees: 4.9) 1.8 to 2.6 counts, 29.6 to 31.2 dB.
    // Infinity: knots whatever the drift.
    double sliceKnotsMaxDriftVoxels = 1.3;
    // Window culling (QualitySetting's "w", cpu/CastPlan.hpp's cullTiles), for the cpu backend's mip
    // and minip without falloff: a ray skips the planes whose samples the window cannot show (all
    // below its bottom, none above the ray's maximum so far, or the ray saturated already), bounded by
    // per-tile voxel extremes. Exact in display counts, but what it casts is right for this window
    // only, so it re-maps a cached projection when there is one and never fills the cache. Mip with
    // falloff casts display values, never cached, so the cpu backend culls it always (exactly: each
    // sample is bounded by the pass's greatest weight times the window of the bound). Mean and the
    // other backends render the view as they would without it.
    bool windowCulled = false;
    // The brick skip (cpu/CastPlan.hpp's brickSkip; gl/GlBrickBounds.hpp), for mip and minip
    // without falloff: a ray skips the samples that cannot pass its maximum so far (mip: every voxel
    // they read at most that maximum, by per-tile or per-brick voxel extremes; minip: at least its
    // minimum). Independent of the window and exact (the HU projection is the same bits), so it may
    // serve accurate, cached renders. Off by default: on the phantom and a brain MRI it skipped
    // 0 to 5 % of the cpu backend's passes and cost it 2 to 11 % more CPU time, and llvmpipe 3 to 4 %
    // more in mip (server/render/README.md). SLABCAST_CPU_BRICK_SKIP=1 and SLABCAST_GL_BRICK_SKIP=1
    // (or 0) turn it on (off) for a whole process; the reference ignores it.
    bool brickSkip = false;
};

struct RenderStats {
    bool fromProjectionCache = false;  // only the window/level pass ran
    int planesCast = 0;                // planes each ray visited (those inside the volume's z range)
    int eyesCast = 0;                  // 1 when parallax is 0, else 2
    long long raysCast = 0;            // a refined render's rays, coarse and exact, both eyes (else 0)
    long long passesCulled = 0;        // window culling: the (vector of pixels, pass of planes) skipped
    long long passesSkipped = 0;       // the brick skip (no window culling): the same, skipped
    long long passesTested = 0;        // the (vector, pass) that culling or the skip decided on
};

class Renderer {
  public:
    virtual ~Renderer() = default;

    // e.g. "reference", "gl-egl (llvmpipe ...)".
    virtual std::string name() const = 0;

    // Uploads (or adopts) a volume; the returned id is what render() takes. Uploading the same
    // shared_ptr twice returns the same id without a second upload.
    virtual proto::Result<int> addVolume(std::shared_ptr<const volume::Volume> volume) = 0;

    virtual proto::Result<StereoPair> render(int volumeId, const proto::View& view,
                                             const RenderOptions& options, RenderStats* stats = nullptr) = 0;
};

}  // namespace slabcast::render
