// The state one castRows call shares between the kernel's parts (RaySetup, WindowCull, RowPath,
// ChunkPath): the band's per-pixel tables (BandState, one per thread) and the call's own values
// (CastContext), which the parts take in place of the captured locals of the one function the
// kernel was. Per Highway target, like every part: included once per target by RayCastKernel.cpp.
// Thread-safe as castRows is: a CastContext belongs to one call on one thread.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "render/cpu/CastPlan.hpp"

#if defined(SLABCAST_RENDER_CPU_KERNEL_CAST_CONTEXT_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SLABCAST_RENDER_CPU_KERNEL_CAST_CONTEXT_INL_H_
#undef SLABCAST_RENDER_CPU_KERNEL_CAST_CONTEXT_INL_H_
#else
#define SLABCAST_RENDER_CPU_KERNEL_CAST_CONTEXT_INL_H_
#endif

#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The vectors every part works in: a float lane a pixel, and its int32 indices.
using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;

constexpr float BIG = 1.0e30f;

// Planes a pass of the band walks before moving to the next vector. In ray order (all planes for a
// vector, then the next vector) an unrotated view reads the same (i, j) of every slice in turn, and
// slices 512 KiB apart all map to the same cache sets: measured 22.6 pairs/s at N = 45 straight
// against 42.6 rotated. Walking the band a few planes at a time keeps each pass's slices few (and
// the accumulators of a band of rows stay in L1/L2 between passes).
constexpr int PLANES_PER_PASS = 6;

// The most registers of a plane row that the row path's vectors pick their neighbours from (a
// refined render's coarse grid of scale 4 spans about 4 vectors of the row; beyond, they gather).
constexpr int WINDOW_REGISTERS = 4;

// How far (HU) a sample may round past the extremes of its voxels: a few float roundings of values
// within int16 (ulp 0.004 at 32768), so that a culled pass is one whose samples are surely bounded.
constexpr float CULL_MARGIN = 0.05f;

// The chunk path's chunks (ChunkPath-inl.h): columns a chunk, and the largest scratch it builds for
// a plane, in pixels of the chunk (beyond it, a grazing footprint, the samples read the volume
// directly). A chunk is its band's rows (CpuRenderer's CHUNK_ROWS_PER_TASK, 32) by 128 columns: a
// rotated row of pixels drifts in y across its chunk, so a wider and taller chunk's scratch box
// holds fewer voxels a sample, and its per-plane set-up is shared by more of them. Measured
// (2026-12-24, one thread, 512x512 stereo mip rotated 20/15, N = 45, median of 5): 8 x 64 24.8 ms a
// pair, 16 x 64 23.3, 16 x 128 22.3, 32 x 128 21.3, 64 x 128 21.0, 32 x 256 20.7 (its scratch no
// longer fits L2 on smaller caches than this Zen 5's).
constexpr int CHUNK_PIXELS = 128;
constexpr int SCRATCH_AREA = 4;

// Per-thread state of one band of rows: per pixel the ray tables (ax, bx, ay, by: the crossing of
// plane m is (ax + m bx, ay + m by) in index space), the valid plane range and the accumulators.
struct BandState {
    std::vector<float> ax, bx, ay, by, mLo, mHi, acc, acc2, weight;
    std::vector<float> vecLo, vecHi;  // per vector: the union of its lanes' plane ranges
    // Per vector, on a view the chunk path casts: 1 where its lanes' crossings of every plane it sees
    // increase with the lane (by a margin well past the float rounding), -1 where they decrease, 0
    // where neither is sure (RaySetup-inl.h's laneOrder).
    std::vector<std::int8_t> vecOrder;
    // With a cast mask: per row, the columns of its flagged pixels, packed from the row's first lane.
    std::vector<int32_t> columns;
    std::vector<int> counts;
    // The chunk path's z-interpolated footprints, one for each plane of a pass.
    std::vector<float> scratch[PLANES_PER_PASS];
    // The row path's y and z interpolation of a row, one for each plane of a pass (RowPath-inl.h).
    std::vector<float> planeRows;
    // Culling: per vector of a row or chunk, whether it skips the pass; the tile bounds it tests.
    std::vector<std::uint8_t> skipVector;
    std::vector<float> tileBounds;

    void resize(std::size_t pixels, std::size_t vectors) {
        for (auto* v : {&ax, &bx, &ay, &by, &mLo, &mHi, &acc, &acc2, &weight}) {
            v->resize(pixels);
        }
        vecLo.resize(vectors);
        vecHi.resize(vectors);
        vecOrder.resize(vectors);
    }
};

// One call's values: what it casts (plan, eye, rows) and how its band is laid out. Made by
// castRowsMode (CastRows-inl.h); bandLo, bandHi by the set-up; culled counted by the culls.
struct CastContext {
    const CastPlan& p;
    const CastEye& e;
    BandState& band;
    int v0 = 0;                         // the band's first row in the eye's image
    int rows = 0;                       // rows in the band
    int rowVectors = 0;                 // vectors a row of the image fills
    std::size_t stride = 0;             // floats a row of the band's tables (rowVectors vectors)
    bool packed = false;                // a cast mask packs each row's flagged pixels (RaySetup-inl.h)
    bool culling = false;               // window culling: a cullable mode and tiles to bound by
    bool planesOnOneSide = false;       // every plane lies on one side of the eye (hullBox)
    float bandLo = BIG, bandHi = -BIG;  // the planes some vector of the band can see
    std::int64_t culled = 0;            // vectors x passes skipped by culling
    std::int64_t tested = 0;            // vectors x passes culling decided on
    std::int64_t probed = 0;            // of those, tested against the tiles (WindowCull-inl.h)
    // The brick skip's probe of the pass it is in (WindowCull-inl.h's skipNotTested): its first
    // plane, the counts when it began, and whether the rest of the pass goes untested.
    int skipPass = -1;
    std::int64_t passProbed0 = 0, passCulled0 = 0;
    bool passUntested = false;

    static int lanes() { return static_cast<int>(hn::Lanes(DF())); }
    // Pixels (lanes) in row r: all of them, or its packed ones.
    int rowPixels(int r) const { return packed ? band.counts[static_cast<std::size_t>(r)] : p.width; }
    // The vectors of row r that hold pixels (a packed row's vectors past its pixels see nothing).
    int liveVectors(int r) const { return (rowPixels(r) + lanes() - 1) / lanes(); }
    // The first of vector k of row r's floats in the band's per-pixel tables.
    std::size_t at(int r, int k) const {
        return static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(k) * lanes();
    }
};

// The planes within [first, last] that some vector of rows [r0, r1) x vectors [k0, k1) of the band
// can see (its lanes' plane ranges), as [mFirst, mLast]; false when there are none.
inline bool visiblePlanes(const CastContext& c, int r0, int r1, int k0, int k1, int first, int last,
                          int& mFirst, int& mLast) {
    float lo = BIG, hi = -BIG;
    for (int r = r0; r < r1; ++r) {
        for (int k = k0; k < k1; ++k) {
            const std::size_t vec = static_cast<std::size_t>(r) * c.rowVectors + static_cast<std::size_t>(k);
            if (c.band.vecLo[vec] <= c.band.vecHi[vec]) {
                lo = std::min(lo, c.band.vecLo[vec]);
                hi = std::max(hi, c.band.vecHi[vec]);
            }
        }
    }
    mFirst = std::max(first, static_cast<int>(std::min(lo, 1.0e9f)));
    mLast = std::min(last, static_cast<int>(std::max(hi, -1.0f)));
    return mFirst <= mLast;
}

// The integer parts of floats known to lie in [0, 2^31): cell coordinates, clamped to the volume
// first. The target's bare truncation, without ConvertTo's fix-up of lanes out of int32's range
// (four more instructions a vector on x86, which no lane here needs): the same integers.
HWY_INLINE VI truncateInRange(VF v) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
    return VI{_mm512_cvttps_epi32(v.raw)};
#elif HWY_ARCH_X86 && HWY_TARGET == HWY_AVX2
    return VI{_mm256_cvttps_epi32(v.raw)};
#elif HWY_ARCH_X86 && (HWY_TARGET == HWY_SSE4 || HWY_TARGET == HWY_SSSE3)
    return VI{_mm_cvttps_epi32(v.raw)};
#else
    return hn::ConvertTo(DI(), v);
#endif
}

// Whether plane mf is within each lane's plane range.
HWY_INLINE auto inRange(VF mf, VF mLo, VF mHi) {
    return hn::And(hn::Ge(mf, mLo), hn::Le(mf, mHi));
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_CAST_CONTEXT_INL_H_
