// The chunk path: any view whose rows do not run along volume x, in chunks of the band (its rows x
// CHUNK_PIXELS columns), a plane at a time. Where a chunk's rays meet the plane in a compact
// footprint, the plane's z interpolation over the footprint's bounding box goes once into a float
// scratch, and each sample gathers two x-pairs of floats from it (two 64-bit gathers a row of
// samples: half the gathered elements of four int16 pairs); a grazing footprint, a packed chunk or
// the portable scalar target reads the four int16 pairs straight from the volume (VolumeSample).
// Per Highway target (see CastContext-inl.h).

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "render/cpu/CastPlan.hpp"

#if defined(SLABCAST_RENDER_CPU_KERNEL_CHUNK_PATH_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SLABCAST_RENDER_CPU_KERNEL_CHUNK_PATH_INL_H_
#undef SLABCAST_RENDER_CPU_KERNEL_CHUNK_PATH_INL_H_
#else
#define SLABCAST_RENDER_CPU_KERNEL_CHUNK_PATH_INL_H_
#endif

#include <hwy/highway.h>

#include "render/cpu/kernel/Accumulate-inl.h"
#include "render/cpu/kernel/CastContext-inl.h"
#include "render/cpu/kernel/ChunkFootprint-inl.h"
#include "render/cpu/kernel/VolumeSample-inl.h"
#include "render/cpu/kernel/WindowCull-inl.h"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {

// How each plane of a pass is read by a chunk: skipped (no ray of the chunk meets the volume
// there), from its scratch (built first, all of them), or from the volume.
enum class ChunkRead { Skip, Scratch, Volume };

struct ChunkPlanes {
    ChunkRead read[PLANES_PER_PASS];
    Footprint footprints[PLANES_PER_PASS];
};

// How the chunk of columns [c0, c1) reads planes [mFirst, mLast] of the pass starting at `pass`;
// builds the scratches it reads.
inline void planChunkReads(CastContext& c, int c0, int c1, int pass, int mFirst, int mLast,
                           ChunkPlanes& planes) {
    const CastPlan& p = c.p;
    const int lanes = CastContext::lanes();
    const int uA = c0 * lanes, uB = std::min(c1 * lanes, p.width) - 1;
    // A packed chunk is no rectangle of pixels: it reads the volume.
    const bool convex = !c.packed && footprintIsConvex(c.e, p.pixelStride, c.v0, c.v0 + c.rows - 1, uA, uB);
    for (int m = mFirst; m <= mLast; ++m) {
        const int i = m - pass;
        Footprint& fp = planes.footprints[i];
        if (convex && !chunkFootprint(c, uA, uB, m, fp)) {
            planes.read[i] = ChunkRead::Skip;
            continue;
        }
        const bool compact = fp.width() * fp.height() <= SCRATCH_AREA * c.rows * (uB - uA + 1);
        planes.read[i] = p.footprintScratch && HWY_TARGET != HWY_SCALAR && convex && compact
                             ? ChunkRead::Scratch
                             : ChunkRead::Volume;
#if HWY_TARGET != HWY_SCALAR
        if (planes.read[i] == ChunkRead::Scratch) {
            buildScratch(p, m, fp, c.band.scratch[static_cast<std::size_t>(i)]);
        }
#endif
    }
}

// The vector at `at` walks planes [mBegin, mEnd] of the pass with its accumulators in registers.
// nxm1, nym1, nxm2i, nym1i, nxi: the volume's bounds as its samples clamp to them (nx - 1, ny - 1,
// nx - 2 but at least 0, ny - 1, nx), passed in so that they are set once a chunk, not a vector.
template <CastMode MODE>
HWY_INLINE void walkChunkVector(CastContext& c, const ChunkPlanes& planes, VF nxm1, VF nym1, VI nxm2i,
                                VI nym1i, VI nxi, std::size_t at, int pass, int mBegin, int mEnd) {
    const DF df;
    const CastPlan& p = c.p;
    const BandState& band = c.band;
    const VF zero = hn::Zero(df);
    const VF ax = hn::LoadU(df, &band.ax[at]), bx = hn::LoadU(df, &band.bx[at]);
    const VF ay = hn::LoadU(df, &band.ay[at]), by = hn::LoadU(df, &band.by[at]);
    const VF mLo = hn::LoadU(df, &band.mLo[at]), mHi = hn::LoadU(df, &band.mHi[at]);
    VF acc, acc2, weight;
    loadAccumulators(band, at, acc, acc2, weight);
    // The least i0 of the vector's lanes over the pass, when every lane's cells on every plane of it
    // fit two vectors from there (scratchSample): each lane's i0 is monotone in m, so its extremes
    // are at mBegin and mEnd.
    [[maybe_unused]] int xBase = -1;
#if HWY_TARGET != HWY_SCALAR
    {
        const DI di;
        const auto cell = [&](int m) HWY_ATTR {
            const VF cx =
                hn::Min(hn::Max(hn::MulAdd(hn::Set(df, static_cast<float>(m)), bx, ax), zero), nxm1);
            return hn::Min(hn::ConvertTo(di, cx), nxm2i);
        };
        const VI first = cell(mBegin), last = cell(mEnd);
        const int lo = hn::GetLane(hn::MinOfLanes(di, hn::Min(first, last)));
        const int hi = hn::GetLane(hn::MaxOfLanes(di, hn::Max(first, last)));
        if (hi + 1 - lo <= 2 * CastContext::lanes() - 1) {
            xBase = lo;
        }
    }
#endif
    for (int m = mBegin; m <= mEnd; ++m) {
        const int i = m - pass;
        if (planes.read[i] == ChunkRead::Skip) {
            continue;
        }
        const VF mf = hn::Set(df, static_cast<float>(m));
        const VF cx = hn::Min(hn::Max(hn::MulAdd(mf, bx, ax), zero), nxm1);
        const VF cy = hn::Min(hn::Max(hn::MulAdd(mf, by, ay), zero), nym1);
        VF value;
#if HWY_TARGET != HWY_SCALAR
        if (planes.read[i] == ChunkRead::Scratch) {
            value = scratchSample(band.scratch[static_cast<std::size_t>(i)], planes.footprints[i], cx, cy,
                                  nxm2i, xBase);
        } else
#endif
        {
            value = volumeSample(p, m, cx, cy, nxm2i, nym1i, nxi);
        }
        accumulate<MODE>(p, value, inRange(mf, mLo, mHi), m, acc, acc2, weight);
    }
    storeAccumulators<MODE>(c.band, at, acc, acc2, weight);
}

// The chunk of columns of vectors [c0, c1) in the pass starting at `pass`: its vectors' culling,
// its planes' scratches, its vectors' walks.
template <CastMode MODE>
void castChunkPass(CastContext& c, int c0, int c1, int pass) {
    const int passEnd = pass + PLANES_PER_PASS - 1;
    int mFirst, mLast;
    if (!visiblePlanes(c, 0, c.rows, c0, c1, pass, passEnd, mFirst, mLast)) {
        return;
    }
    // (CULLABLE first: the other modes compile no culling.)
    const bool culling = CULLABLE<MODE> && c.culling;
    if (culling && !cullChunk<MODE>(c, c0, c1, mFirst, mLast)) {
        return;
    }
    ChunkPlanes planes;
    planChunkReads(c, c0, c1, pass, mFirst, mLast, planes);
    const DF df;
    const DI di;
    const CastPlan& p = c.p;
    const VF nxm1 = hn::Set(df, static_cast<float>(p.nx - 1));
    const VF nym1 = hn::Set(df, static_cast<float>(p.ny - 1));
    const VI nxm2i = hn::Set(di, std::max(p.nx - 2, 0));
    const VI nym1i = hn::Set(di, p.ny - 1);
    const VI nxi = hn::Set(di, p.nx);
    const int chunkWidth = c1 - c0;
    for (int r = 0; r < c.rows; ++r) {
        for (int k = c0; k < c1; ++k) {
            int mBegin, mEnd;
            if ((culling && c.band.skipVector[static_cast<std::size_t>(r * chunkWidth + k - c0)] != 0) ||
                !visiblePlanes(c, r, r + 1, k, k + 1, mFirst, mLast, mBegin, mEnd)) {
                continue;
            }
            walkChunkVector<MODE>(c, planes, nxm1, nym1, nxm2i, nym1i, nxi, c.at(r, k), pass, mBegin, mEnd);
        }
    }
}

// The chunk path over the band's plane range, PLANES_PER_PASS planes a pass.
template <CastMode MODE>
void castChunks(CastContext& c) {
    const int chunkVectors = std::max(1, CHUNK_PIXELS / CastContext::lanes());
    // The vectors any row of the band fills (a packed band's rows hold their pixels first).
    int bandVectors = 0;
    for (int r = 0; r < c.rows; ++r) {
        bandVectors = std::max(bandVectors, c.liveVectors(r));
    }
    for (int pass = static_cast<int>(c.bandLo); pass <= static_cast<int>(c.bandHi); pass += PLANES_PER_PASS) {
        for (int c0 = 0; c0 < bandVectors; c0 += chunkVectors) {
            castChunkPass<MODE>(c, c0, std::min(bandVectors, c0 + chunkVectors), pass);
        }
    }
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_CHUNK_PATH_INL_H_
