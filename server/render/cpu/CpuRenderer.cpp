#include "render/cpu/CpuRenderer.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <span>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "render/HeapTuning.hpp"
#include "render/RenderChecks.hpp"
#include "render/WindowMap.hpp"
#include "render/cpu/RayCastKernel.hpp"
#include "render/cpu/Refinement.hpp"
#include "render/cpu/SliceKnots.hpp"
#include "render/cpu/TbbHandOver.hpp"

namespace slabcast::render::cpu {

using proto::ErrorCode;
using proto::makeError;
using proto::ProjectionMode;

namespace {

constexpr std::size_t CACHE_ENTRIES = 4;
constexpr std::size_t CACHE_BYTES = 256u << 20;
// Rows a task casts: small enough that two cores share a 512-row eye evenly (64 tasks an eye),
// large enough that a task's set-up and TBB's own cost stay under 1 % (measured: 4 to 16 rows are
// within noise of each other at 512x512; 1 row is 5 % slower).
constexpr int ROWS_PER_TASK = 8;
// The chunk path's (rotated views') band: its chunks are the band's rows tall, and a taller chunk
// casts more samples from each scratch it builds (kernel/CastContext-inl.h, CHUNK_PIXELS).
constexpr int CHUNK_ROWS_PER_TASK = 32;
// The largest image side the renderer accepts (the view's own limit is lower; this guards the
// arithmetic and the allocation).
constexpr int MAX_IMAGE_SIDE = 16384;

CastMode castMode(ProjectionMode mode, bool weighted) {
    switch (mode) {
        case ProjectionMode::Mip:
            return weighted ? CastMode::WeightedMaxDisplay : CastMode::MaxHu;
        case ProjectionMode::MinIp:
            return CastMode::MinHu;
        case ProjectionMode::Mean:
            return weighted ? CastMode::WeightedMeanHu : CastMode::MeanHu;
    }
    return CastMode::MaxHu;
}

// The plan for a view whose slab meets the volume (planes not empty).
CastPlan makePlan(const proto::StereoGeometry& g, const proto::View& view, const int16_t* voxels,
                  bool footprintScratch) {
    const proto::SlabPlanes& planes = g.planes;
    const glm::ivec3 n = g.volume.dims;
    CastPlan p;
    p.voxels = voxels;
    p.nx = n.x;
    p.ny = n.y;
    p.nz = n.z;
    p.sx = g.volume.spacingMm.x;
    p.sy = g.volume.spacingMm.y;
    p.width = view.image.width;
    p.height = view.image.height;
    const bool weighted = planes.falloffPerPlane != 0.0 && view.mode != ProjectionMode::MinIp;
    p.mode = castMode(view.mode, weighted);
    p.planeCount = planes.lastInside - planes.firstInside + 1;
    p.dz = planes.stepMm;
    p.planeZ0 = planes.planeZMm(planes.firstInside);
    const auto count = static_cast<std::size_t>(p.planeCount);
    p.slice0.resize(count);
    p.slice1.resize(count);
    p.sliceWeight.resize(count);
    p.mipWeight.resize(count);
    const std::int64_t sliceSize = static_cast<std::int64_t>(n.x) * n.y;
    for (int m = 0; m < p.planeCount; ++m) {
        const int plane = planes.firstInside + m;
        // The plane's continuous slice index, clamped to the outermost centres as the reference does.
        const double kz =
            std::clamp(planes.planeZMm(plane) / g.volume.spacingMm.z + n.z * 0.5 - 0.5, 0.0, double(n.z - 1));
        const int k0 = static_cast<int>(std::floor(kz));
        const int k1 = std::min(k0 + 1, n.z - 1);
        const auto i = static_cast<std::size_t>(m);
        p.slice0[i] = k0 * sliceSize;
        p.slice1[i] = k1 * sliceSize;
        p.sliceWeight[i] = k1 == k0 ? 0.0f : static_cast<float>(kz - k0);
        p.mipWeight[i] = static_cast<float>(planes.weight(plane));
    }
    p.decay = static_cast<float>(std::exp(-planes.falloffPerPlane));
    p.level = static_cast<float>(view.window.level);
    p.invWidth = static_cast<float>(1.0 / view.window.width);
    for (int e = 0; e < 2; ++e) {
        const proto::EyeRays& rays = g.eyes[static_cast<std::size_t>(e)];
        CastEye& c = p.eyes[e];
        const glm::dvec3 origin = rays.pixelOriginMm - rays.eyeMm;
        for (int a = 0; a < 3; ++a) {
            c.eyeMm[a] = rays.eyeMm[a];
            c.rayOrigin[a] = origin[a];
            c.screenOrigin[a] = rays.pixelOriginMm[a];
            c.stepU[a] = rays.pixelStepUMm[a];
            c.stepV[a] = rays.pixelStepVMm[a];
        }
        c.zeta0 = planes.planeZMm(planes.firstInside) - rays.eyeMm.z;
        // zeta_m = zeta0 + m dz changes sign at m = -zeta0 / dz: the first m strictly in front of an
        // eye looking up z, and the last one for an eye looking down (as the GL path).
        const double cross = std::clamp(-c.zeta0 / planes.stepMm, -1e7, 1e7);
        c.frontLo = std::floor(cross) + 1;
        c.frontHi = std::ceil(cross) - 1;
    }
    p.footprintScratch = footprintScratch;
    p.rowsAlongX = p.eyes[0].stepU[1] == 0 && p.eyes[0].stepU[2] == 0 && p.eyes[1].stepU[1] == 0 &&
                   p.eyes[1].stepU[2] == 0;
    return p;
}

// Window culling only where the window hides at least this share of the slab's tiles whole.
constexpr double CULL_LEAST_HIDDEN_SHARE = 0.1;

// Each plane's two slices as slice numbers (CastPlan::sliceIndex0, sliceIndex1), for the tiles.
void setSliceIndices(CastPlan& p) {
    const std::int64_t sliceSize = static_cast<std::int64_t>(p.nx) * p.ny;
    p.sliceIndex0.resize(p.slice0.size());
    p.sliceIndex1.resize(p.slice1.size());
    for (std::size_t m = 0; m < p.slice0.size(); ++m) {
        p.sliceIndex0[m] = static_cast<int>(p.slice0[m] / sliceSize);
        p.sliceIndex1[m] = static_cast<int>(p.slice1[m] / sliceSize);
    }
}

// Turns window culling on for a mip or minip plan (CastPlan::cullTiles): the window's ends as the HU
// at and below which windowMap gives 0 and at and above which it gives full scale (its count is
// monotone in v, so one value each bounds the rest), and each plane's slice numbers.
void cullForWindow(CastPlan& p, const TileExtremes& tiles, const proto::View& view) {
    if (p.mode != CastMode::MaxHu && p.mode != CastMode::MinHu && p.mode != CastMode::WeightedMaxDisplay) {
        return;
    }
    const int scale = view.image.bits == 16 ? 65535 : 255;
    // windowMap's own count of one value, so that the ends follow its float arithmetic.
    const auto displayCount = [&](float v) {
        uint16_t count = 0;
        windowMap(std::span<const float>(&v, 1), view.window, view.image.bits,
                  std::span<uint16_t>(&count, 1));
        return static_cast<int>(count);
    };
    float bottom = static_cast<float>(view.window.level - 0.5 * view.window.width);
    float top = static_cast<float>(view.window.level + 0.5 * view.window.width);
    // A few steps settle the rounding of the ends; a window whose ends do not settle (not finite)
    // culls nothing at that end.
    for (int i = 0; i < 64 && displayCount(bottom) != 0; ++i) {
        bottom = std::nextafter(bottom, -INFINITY);
    }
    for (int i = 0; i < 64 && displayCount(top) != scale; ++i) {
        top = std::nextafter(top, INFINITY);
    }
    const float floor = std::isfinite(bottom) && displayCount(bottom) == 0 ? bottom : -INFINITY;
    const float ceiling = std::isfinite(top) && displayCount(top) == scale ? top : INFINITY;
    setSliceIndices(p);
    // Where the window hides almost nothing (the lung window's bottom is below air), culling finds
    // little to skip and its tests cost up to a fifth of the cast (server/render/README.md): off.
    const int k0 = *std::min_element(p.sliceIndex0.begin(), p.sliceIndex0.end());
    const int k1 = *std::max_element(p.sliceIndex1.begin(), p.sliceIndex1.end());
    if (tiles.hiddenShare(k0, k1, floor, ceiling) < CULL_LEAST_HIDDEN_SHARE) {
        return;
    }
    p.cullFloor = floor;
    p.cullTop = ceiling;
    p.cullTiles = &tiles;
}

// Turns the brick skip on for a mip or minip plan without window culling (CastPlan::brickSkip):
// the culling's tests with a floor and top that no sample reaches, so that only each lane's own
// maximum (minimum) so far lets it skip, whatever the window.
void skipBricks(CastPlan& p, const TileExtremes& tiles) {
    if (p.mode != CastMode::MaxHu && p.mode != CastMode::MinHu) {
        return;
    }
    p.brickSkip = true;
    if (p.cullTiles != nullptr) {
        return;  // window culling: its floor and top, with the running tests made everywhere
    }
    setSliceIndices(p);
    p.cullFloor = -INFINITY;
    p.cullTop = INFINITY;
    p.cullTiles = &tiles;
}

// round(scale g) of display values in [0, 1] (WeightedMaxDisplay's output).
void quantizeDisplay(std::span<const float> g, int bits, std::span<uint16_t> out) {
    const float scale = bits == 16 ? 65535.0f : 255.0f;
    for (std::size_t i = 0; i < out.size(); ++i) {
        out[i] = static_cast<uint16_t>(static_cast<int>(g[i] * scale + 0.5f));
    }
}

// SLABCAST_CPU_THREADS=N (when the caller asked for all cores) and SLABCAST_CPU_SIMD=avx3|avx2|sse4|
// scalar override the defaults, for measurements on one machine (README.md's tables), as does
// SLABCAST_CPU_SCRATCH=0 (the general path without its footprint scratch). Read once, at construction.
int threadsFromEnvironment(int threads) {
    const char* env = std::getenv("SLABCAST_CPU_THREADS");
    const int n = env ? std::atoi(env) : 0;
    return threads > 0 ? threads : n > 0 ? n : tbb::this_task_arena::max_concurrency();
}

// SLABCAST_CPU_CULL=0: mip with falloff without window culling (for measurements).
bool cullWeightedFromEnvironment() {
    const char* env = std::getenv("SLABCAST_CPU_CULL");
    return !(env && std::string(env) == "0");
}

bool footprintScratchFromEnvironment() {
    const char* env = std::getenv("SLABCAST_CPU_SCRATCH");
    return !(env && std::string(env) == "0");
}

// SLABCAST_CPU_BRICK_SKIP=1 or 0: the brick skip on or off for every render, whatever
// RenderOptions::brickSkip says (for measurements and for serving with it); otherwise unset (-1).
int brickSkipFromEnvironment() {
    const char* env = std::getenv("SLABCAST_CPU_BRICK_SKIP");
    return env && std::string(env) == "1" ? 1 : env && std::string(env) == "0" ? 0 : -1;
}

void simdFromEnvironment() {
    if (const char* env = std::getenv("SLABCAST_CPU_SIMD"); env && *env) {
        forceKernelTarget(env);  // an unknown or unsupported name leaves the best target
    }
}

}  // namespace

struct CpuRenderer::Arena {
    explicit Arena(int threads) : arena(threads) {}
    tbb::task_arena arena;
    // Addresses only: the hand-over to the arena's threads and back, for ThreadSanitizer (TbbHandOver.hpp).
    char toTasks = 0;
    char fromTasks = 0;
};

CpuRenderer::CpuRenderer(int threads)
    : mThreads(threadsFromEnvironment(threads)),
      mArena(std::make_unique<Arena>(mThreads)),
      mCache(CACHE_ENTRIES, CACHE_BYTES),
      mFootprintScratch(footprintScratchFromEnvironment()),
      mCullWeighted(cullWeightedFromEnvironment()),
      mBrickSkip(brickSkipFromEnvironment()) {
    keepFrameBuffersOnHeap();
    simdFromEnvironment();
}

CpuRenderer::~CpuRenderer() = default;

std::string CpuRenderer::name() const {
    return "cpu (" + kernelTarget() + ", " + std::to_string(mThreads) +
           (mThreads == 1 ? " thread)" : " threads)");
}

proto::Result<int> CpuRenderer::addVolume(std::shared_ptr<const volume::Volume> volume) {
    if (!volume || volume->voxelCount() == 0 || volume->hu.size() != volume->voxelCount()) {
        return makeError(ErrorCode::CorruptData, "cpu renderer: empty or inconsistent volume");
    }
    // The kernel's gather offsets are int32 bytes within a slice.
    if (static_cast<std::uint64_t>(volume->dims.x) * volume->dims.y * 2 > 0x7fffffffu) {
        return makeError(ErrorCode::TooLarge, "cpu renderer: a slice of " + std::to_string(volume->dims.x) +
                                                  "x" + std::to_string(volume->dims.y) +
                                                  " voxels is over 2 GiB");
    }
    for (const auto& [id, v] : mVolumes) {
        if (v.volume == volume) {
            return id;
        }
    }
    const int id = mVolumes.empty() ? 1 : mVolumes.rbegin()->first + 1;
    ResidentVolume resident{volume, {}, nullptr};
    if (volume->dims.x == 1) {
        resident.padded.reserve(volume->hu.size() + 1);
        resident.padded.assign(volume->hu.begin(), volume->hu.end());
        resident.padded.push_back(0);
    }
    // The brick skip's and culling's bounds, once at load (1/32 of the volume's bytes, one pass).
    resident.tiles =
        std::make_unique<TileExtremes>(resident.voxels(), volume->dims.x, volume->dims.y, volume->dims.z);
    mVolumes.emplace(id, std::move(resident));
    return id;
}

template <class Task>
void CpuRenderer::runTasks(int count, const Task& task) {
    tbbHandOut(&mArena->toTasks);
    mArena->arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, count), [&](const tbb::blocked_range<int>& r) {
            tbbTakeOver(&mArena->toTasks);
            for (int i = r.begin(); i != r.end(); ++i) {
                task(i);
            }
            tbbHandOut(&mArena->fromTasks);
        });
    });
    tbbTakeOver(&mArena->fromTasks);
}

void CpuRenderer::castAndWindow(const CastPlan* plan, int eyes, float* hu, const proto::View& view,
                                StereoPair& pair) {
    const int width = view.image.width, height = view.image.height;
    const int rowsPerTask = plan && !plan->rowsAlongX ? CHUNK_ROWS_PER_TASK : ROWS_PER_TASK;
    const int bands = (height + rowsPerTask - 1) / rowsPerTask;
    const std::size_t eyePixels = static_cast<std::size_t>(width) * height;
    const bool display = plan && plan->mode == CastMode::WeightedMaxDisplay;
    GreyImage* images[2] = {&pair.left, &pair.right};
    // A rotated view's band casts both eyes in one task, which share their plane interpolations
    // (castRowsOfBothEyes); other views cast an eye a task.
    const bool bothEyes = plan && !plan->rowsAlongX && eyes == 2;
    const int eyesPerTask = bothEyes ? 2 : 1;
    runTasks(eyes / eyesPerTask * bands, [&](int task) {
        const int firstEye = task / bands;
        const int v0 = (task % bands) * rowsPerTask;
        const int v1 = std::min(v0 + rowsPerTask, height);
        const auto eyeHu = [&](int eye) { return hu + static_cast<std::size_t>(eye) * eyePixels; };
        if (bothEyes) {
            castRowsOfBothEyes(*plan, v0, v1, eyeHu(0), eyeHu(1));
        } else if (plan) {
            castRows(*plan, firstEye, v0, v1, eyeHu(firstEye));
        }
        // Windowed while the band's projection is still in cache, on the same core.
        const std::size_t first = static_cast<std::size_t>(v0) * width;
        const std::size_t count = static_cast<std::size_t>(v1 - v0) * width;
        for (int eye = firstEye; eye < firstEye + eyesPerTask; ++eye) {
            const std::span<const float> in(eyeHu(eye) + first, count);
            const std::span<uint16_t> out(images[eye]->pixels.data() + first, count);
            if (display) {
                quantizeDisplay(in, view.image.bits, out);
            } else {
                windowMap(in, view.window, view.image.bits, out);
            }
        }
    });
}

long long CpuRenderer::castRefined(const CastPlan& plan, int eyes, int scale, int thresholdCounts,
                                   float* full, const proto::View& view, StereoPair& pair) {
    const CoarseGrid grid{scale, plan.width, plan.height};
    CastPlan coarse = plan;
    coarse.pixelStride = scale;
    coarse.width = grid.coarseWidth();
    coarse.height = grid.coarseHeight();
    const std::size_t coarsePixels = static_cast<std::size_t>(coarse.width) * coarse.height;
    const std::size_t eyePixels = static_cast<std::size_t>(plan.width) * plan.height;
    mCoarseCast.resize(coarsePixels * static_cast<std::size_t>(eyes));
    mCoarseDisplay.resize(coarsePixels * static_cast<std::size_t>(eyes));
    mCastMask.resize(eyePixels * static_cast<std::size_t>(eyes));
    const bool display = plan.mode == CastMode::WeightedMaxDisplay;
    GreyImage* images[2] = {&pair.left, &pair.right};

    // The coarse grid, and its display values (what the decision reads).
    const int coarseBands = (coarse.height + ROWS_PER_TASK - 1) / ROWS_PER_TASK;
    runTasks(eyes * coarseBands, [&](int task) {
        const int eye = task / coarseBands;
        const int v0 = (task % coarseBands) * ROWS_PER_TASK;
        const int v1 = std::min(v0 + ROWS_PER_TASK, coarse.height);
        float* cast = mCoarseCast.data() + static_cast<std::size_t>(eye) * coarsePixels;
        castRows(coarse, eye, v0, v1, cast);
        const std::size_t first = static_cast<std::size_t>(v0) * coarse.width;
        const std::size_t count = static_cast<std::size_t>(v1 - v0) * coarse.width;
        displayValues({cast + first, count}, view.window, display,
                      {mCoarseDisplay.data() + static_cast<std::size_t>(eye) * coarsePixels + first, count});
    });

    // Then each band of the view's rows: the exact casts its cells need, its window, and the
    // interpolation of the rest. The cells of a band read coarse rows of the next band: all are cast.
    const int bands = (plan.height + ROWS_PER_TASK - 1) / ROWS_PER_TASK;
    std::atomic<long long> exactRays{0};
    runTasks(eyes * bands, [&](int task) {
        const int eye = task / bands;
        const int v0 = (task % bands) * ROWS_PER_TASK;
        const int v1 = std::min(v0 + ROWS_PER_TASK, plan.height);
        const std::size_t e = static_cast<std::size_t>(eye);
        const float* coarseCast = mCoarseCast.data() + e * coarsePixels;
        const float* coarseDisplay = mCoarseDisplay.data() + e * coarsePixels;
        std::uint8_t* mask = mCastMask.data() + e * eyePixels;
        float* eyeFull = full + e * eyePixels;
        const int flagged =
            markExactCasts(grid, coarseCast, coarseDisplay, thresholdCounts, v0, v1, mask, eyeFull);
        if (flagged > 0) {
            castRows(plan, eye, v0, v1, eyeFull, mask);
            exactRays.fetch_add(flagged, std::memory_order_relaxed);
        }
        // The cast pixels windowed exactly as an accurate render windows them, the rest interpolated.
        interpolateCells(grid, coarseDisplay, mask, eyeFull, display, view.window, view.image.bits, v0, v1,
                         images[eye]->pixels.data());
    });
    return static_cast<long long>(coarsePixels) * eyes + exactRays.load();
}

proto::Result<StereoPair> CpuRenderer::render(int volumeId, const proto::View& view,
                                              const RenderOptions& options, RenderStats* stats) {
    // Nothing escapes a render: an allocation that fails (a huge image) or an exception from a task
    // (oneTBB rethrows it here) becomes the render's error, and the renderer stays usable.
    try {
        return renderOrThrow(volumeId, view, options, stats);
    } catch (const std::bad_alloc&) {
        mLastCast = {};
        mUncached = {};
        mCoarseCast = {};
        mCoarseDisplay = {};
        mCastMask = {};
        std::vector<HostProjection> evicted;
        mCache.clear(evicted);
        return makeError(ErrorCode::TooLarge, "cpu renderer: out of memory for a " +
                                                  std::to_string(view.image.width) + "x" +
                                                  std::to_string(view.image.height) + " pair");
    } catch (const std::exception& e) {
        mLastCast = {};
        std::vector<HostProjection> evicted;
        mCache.clear(evicted);  // an entry may hold a half-cast projection
        return makeError(ErrorCode::Internal, std::string("cpu renderer: ") + e.what());
    }
}

proto::Result<StereoPair> CpuRenderer::renderOrThrow(int volumeId, const proto::View& view,
                                                     const RenderOptions& options, RenderStats* stats) {
    const auto it = mVolumes.find(volumeId);
    if (it == mVolumes.end()) {
        return makeError(ErrorCode::UnknownVolume,
                         "cpu renderer: no volume with id " + std::to_string(volumeId));
    }
    auto geometry = checkedGeometry("cpu renderer", view, it->second.volume->shape(), MAX_IMAGE_SIDE);
    if (!geometry) {
        return geometry.error();
    }
    const proto::StereoGeometry& g = *geometry;
    const int w = view.image.width, h = view.image.height;
    const int eyes = g.monoscopic ? 1 : 2;
    const std::size_t n = static_cast<std::size_t>(w) * h;
    // A refined render decides what to cast on windowed values, so its projection is right for its
    // window only: it neither reads nor fills the cache of HU projections.
    const bool refine = options.refines();
    const bool cacheable = !refine && !options.slicePlanes && options.useProjectionCache &&
                           projectionCacheable(view.mode, g.planes.falloffPerPlane);
    // A culled cast is right for its window only: it re-maps a cached projection, never fills one.
    const bool useCache =
        cacheable && (!options.windowCulled || mCache.find(ProjectionKey::of(volumeId, view)) != nullptr);

    // The projection: from the cache, or cast into a cache entry or the reused uncached buffer.
    float* projection = nullptr;
    bool fromCache = false;
    float* target = nullptr;
    if (useCache) {
        const ProjectionKey key = ProjectionKey::of(volumeId, view);
        if (auto* entry = mCache.find(key)) {
            fromCache = true;
            projection = entry->payload.hu.data();
        } else {
            std::vector<HostProjection> evicted;
            auto& fresh = mCache.insert(key, HostProjection{w, h, {}}, evicted).payload;
            if (!evicted.empty()) {
                fresh.hu = std::move(evicted.front().hu);  // reuse its memory
            }
            fresh.hu.resize(n * static_cast<std::size_t>(eyes));
            target = fresh.hu.data();
        }
    } else {
        mUncached.resize(n * static_cast<std::size_t>(eyes));
        target = mUncached.data();
    }
    StereoPair pair;
    long long raysCast = 0;
    mCulledPasses.store(0, std::memory_order_relaxed);
    mSkippedPasses.store(0, std::memory_order_relaxed);
    mTestedPasses.store(0, std::memory_order_relaxed);
    mLastCast = {};
    GreyImage* images[2] = {&pair.left, &pair.right};
    for (int e = 0; e < 2; ++e) {
        images[e]->width = w;
        images[e]->height = h;
        images[e]->bits = view.image.bits;
    }
    for (int e = 0; e < eyes; ++e) {
        images[e]->pixels.resize(n);
    }
    if (target && g.planes.empty()) {
        // No plane meets the volume: no sample anywhere, which every mode windows to 0.
        std::fill(target, target + n * static_cast<std::size_t>(eyes), PROJECTION_NO_SAMPLE);
        castAndWindow(nullptr, eyes, target, view, pair);
    } else if (target) {
        mLastCast = {target, n * static_cast<std::size_t>(eyes)};
        CastPlan plan = makePlan(g, view, it->second.voxels(), mFootprintScratch);
        if (options.slicePlanes &&
            sliceDriftVoxels(plan, g.volume.spacingMm.z) <= options.sliceKnotsMaxDriftVoxels) {
            toSliceKnots(plan, g.volume.spacingMm.z);
        }
        // Mip with falloff casts display values, never cached, so its accurate render culls too.
        const TileExtremes& tiles = *it->second.tiles;
        if (options.windowCulled || (plan.mode == CastMode::WeightedMaxDisplay && mCullWeighted)) {
            cullForWindow(plan, tiles, view);
        }
        // What window culling skips counts as culled (it includes the brick skip's tests), the rest
        // as skipped.
        const bool culled = plan.cullTiles != nullptr;
        if (mBrickSkip == 1 || (mBrickSkip != 0 && options.brickSkip)) {
            skipBricks(plan, tiles);
        }
        plan.culledPasses = culled ? &mCulledPasses : &mSkippedPasses;
        plan.testedPasses = &mTestedPasses;
        if (refine) {
            raysCast = castRefined(plan, eyes, options.refineScale, options.refineCounts, target, view, pair);
        } else {
            castAndWindow(&plan, eyes, target, view, pair);
        }
    } else {
        castAndWindow(nullptr, eyes, projection, view, pair);  // windows the cached projection
    }
    finishPair(g, fromCache, pair, stats);
    if (stats) {
        stats->raysCast = raysCast;
        stats->passesCulled = mCulledPasses.exchange(0);
        stats->passesSkipped = mSkippedPasses.exchange(0);
        stats->passesTested = mTestedPasses.exchange(0);
    }
    return pair;
}

}  // namespace slabcast::render::cpu
