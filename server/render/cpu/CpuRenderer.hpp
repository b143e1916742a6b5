#pragma once
// The CPU renderer: slab projections cast on the host's cores, for servers without a GPU. Renders
// what the GL and reference renderers render (proto/GEOMETRY.md: every mode, depth falloff, 8 and 16
// bits, stereo and parallax 0) with its own algorithm: per eye, rows of pixels are cast in SIMD
// vectors through the slab's axial planes (RayCastKernel.hpp), the rows spread over a oneTBB arena.
// Volumes are not copied: the renderer keeps the shared_ptr and reads its int16 voxels in place.
// Where the mode allows it (mip without falloff, minip, mean) the cast keeps HU in a small LRU of
// host projections, and a window/level-only change re-maps the cached one (render/WindowMap.hpp).
// One thread at a time calls it (in the server, the render thread); the casting itself runs on the
// arena's threads, and render() returns when the pair is done.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <vector>

#include "render/ProjectionCache.hpp"
#include "render/Renderer.hpp"
#include "render/cpu/CastPlan.hpp"

namespace slabcast::render::cpu {

class CpuRenderer final : public Renderer {
  public:
    // threads: how many cores cast (0: all of them).
    explicit CpuRenderer(int threads = 0);
    ~CpuRenderer() override;
    CpuRenderer(const CpuRenderer&) = delete;
    CpuRenderer& operator=(const CpuRenderer&) = delete;

    // e.g. "cpu (AVX3, 2 threads)": the SIMD target the kernel runs on and the arena's size.
    std::string name() const override;
    proto::Result<int> addVolume(std::shared_ptr<const volume::Volume> volume) override;
    proto::Result<StereoPair> render(int volumeId, const proto::View& view, const RenderOptions& options,
                                     RenderStats* stats = nullptr) override;

    int threads() const { return mThreads; }

    // What the last render cast, before its window (eyes x width x height floats: HU, or display
    // values for mip with falloff); empty when it cast nothing (a window-only change, an empty
    // slab). Valid until the next render; for tests that compare projections bit for bit.
    std::span<const float> lastCast() const { return mLastCast; }

  private:
    struct ResidentVolume {
        std::shared_ptr<const volume::Volume> volume;
        // Only for volumes one voxel wide: the kernel reads x-neighbours as one 32-bit pair, so the
        // last voxel needs one more int16 after it (nx >= 2 volumes read at most to their last voxel).
        std::vector<int16_t> padded;
        const int16_t* voxels() const { return padded.empty() ? volume->hu.data() : padded.data(); }
        // The brick skip's and window culling's bounds, built at load.
        std::unique_ptr<TileExtremes> tiles;
    };
    // A cache entry: eyes x width x height HU (left eye rows, then right).
    struct HostProjection {
        int width = 0;
        int height = 0;
        std::vector<float> hu;
        std::size_t bytes() const { return hu.capacity() * sizeof(float); }
    };
    struct Arena;

    proto::Result<StereoPair> renderOrThrow(int volumeId, const proto::View& view,
                                            const RenderOptions& options, RenderStats* stats);
    // Casts `eyes` eyes of the plan into hu (eyes x width x height; no plan: hu holds them already)
    // and windows them into the pair's images (sized already), band by band on the arena.
    void castAndWindow(const CastPlan* plan, int eyes, float* hu, const proto::View& view, StereoPair& pair);
    // A refined render (RenderOptions::refines): casts the plan's coarse grid, then the pixels whose
    // cells are not flat in display values into full (eyes x width x height), and windows and
    // interpolates into the pair's images. Returns the rays it cast.
    long long castRefined(const CastPlan& plan, int eyes, int scale, int thresholdCounts, float* full,
                          const proto::View& view, StereoPair& pair);
    // Runs task(0 .. count - 1) on the arena, in any order, and returns when all are done.
    template <class Task>
    void runTasks(int count, const Task& task);

    int mThreads;
    std::unique_ptr<Arena> mArena;
    std::map<int, ResidentVolume> mVolumes;
    ProjectionCache<HostProjection> mCache;
    std::vector<float> mUncached;  // the projection of a view that is not cached, reused
    // A refined render's buffers, reused: the coarse grid's casts and display values (eyes x grid) and
    // the exact casts' mask (eyes x width x height).
    std::vector<float> mCoarseCast, mCoarseDisplay;
    std::vector<std::uint8_t> mCastMask;
    bool mFootprintScratch;  // CastPlan::footprintScratch (SLABCAST_CPU_SCRATCH=0: off)
    bool mCullWeighted;      // mip with falloff culls (SLABCAST_CPU_CULL=0: not)
    int mBrickSkip;          // SLABCAST_CPU_BRICK_SKIP: 1 on, 0 off, -1 as RenderOptions::brickSkip says
    std::atomic<std::int64_t> mCulledPasses{0};   // this render's CastPlan::culledPasses, culling it
    std::atomic<std::int64_t> mSkippedPasses{0};  // the same, the brick skip without window culling
    std::atomic<std::int64_t> mTestedPasses{0};   // this render's CastPlan::testedPasses
    std::span<const float> mLastCast;             // lastCast()
};

}  // namespace slabcast::render::cpu
