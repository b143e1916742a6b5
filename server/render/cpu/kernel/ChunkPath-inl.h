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

// How each plane of a pass is read by one eye's chunk: skipped (no ray of the chunk meets the volume
// there), from a scratch (built first, all of them; ScratchInterior where the scratch's footprint
// lies inside the volume, so that the walk leaves out the clamps, which would change nothing), or
// from the volume.
enum class ChunkRead { Skip, Scratch, ScratchInterior, Volume };

struct ChunkPlanes {
    ChunkRead read[PLANES_PER_PASS];
    Footprint footprints[PLANES_PER_PASS];
    const float* scratch[PLANES_PER_PASS];  // the scratch's floats (ChunkFootprint-inl.h)
};

// One eye's chunk in a pass: the planes [mFirst, mLast] it walks (after culling), how it reads them.
struct ChunkEye {
    CastContext* c = nullptr;
    bool live = false;
    bool culling = false;
    int mFirst = 0, mLast = -1;
    ChunkPlanes planes;
};

// The footprint holding both a and b.
inline Footprint footprintUnion(const Footprint& a, const Footprint& b) {
    return {std::min(a.x0, b.x0), std::max(a.x1, b.x1), std::min(a.y0, b.y0), std::max(a.y1, b.y1),
            a.interior && b.interior};
}

inline long long footprintArea(const Footprint& fp) {
    return static_cast<long long>(fp.width()) * fp.height();
}

#if HWY_TARGET != HWY_SCALAR
// A scratch to build: plane m's over fp, into owner's scratch for the plane's place in the pass.
struct ScratchJob {
    int m;
    Footprint fp;
    BandState* owner;
};

// Builds a pass's jobs (in plane order, `pass` its first plane): each owner's run of consecutive
// planes between the same two slices in one sweep over the union of their footprints
// (buildScratches), where the union costs at most a quarter more than their own boxes; the rest
// one by one. Each job's footprint becomes the one its scratch was built over.
inline void buildScratchJobs(const CastPlan& p, ScratchJob* jobs, int count, int pass) {
    bool done[2 * PLANES_PER_PASS] = {};
    for (int j = 0; j < count; ++j) {
        if (done[j]) {
            continue;
        }
        int group[PLANES_PER_PASS];
        int size = 0;
        Footprint all = jobs[j].fp;
        long long ownAreas = 0;
        for (int k = j; k < count && size < PLANES_PER_PASS; ++k) {
            if (done[k] || jobs[k].owner != jobs[j].owner) {
                continue;
            }
            // (slice1 follows from slice0: the next slice, or the last.)
            const Footprint joined = footprintUnion(all, jobs[k].fp);
            const long long areas = ownAreas + footprintArea(jobs[k].fp);
            if (size > 0 && (jobs[k].m != jobs[group[size - 1]].m + 1 ||
                             p.slice0[static_cast<std::size_t>(jobs[k].m)] !=
                                 p.slice0[static_cast<std::size_t>(jobs[j].m)] ||
                             4 * footprintArea(joined) * (size + 1) > 5 * areas)) {
                break;
            }
            all = joined;
            ownAreas = areas;
            group[size++] = k;
        }
        const auto scratchOf = [&](const ScratchJob& job) -> std::vector<float>* {
            return &job.owner->scratch[static_cast<std::size_t>(job.m - pass)];
        };
        int ms[PLANES_PER_PASS];
        std::vector<float>* outs[PLANES_PER_PASS];
        for (int g = 0; g < size; ++g) {
            ScratchJob& job = jobs[group[g]];
            job.fp = all;
            ms[g] = job.m;
            outs[g] = scratchOf(job);
            done[group[g]] = true;
        }
        buildScratches(p, ms, size, all, outs);
    }
}
#endif

// How the eyes' chunks of columns [c0, c1) read their planes of the pass starting at `pass`; builds
// the scratches they read. Both eyes of a stereo pair meet a plane in footprints that differ by the
// parallax (about a voxel at the slab's faces for the default 1 degree), so where both read a plane
// from a scratch they share one over the union of their footprints: half the scratch builds. Where
// the union is much larger than the two (a wide parallax), each eye builds its own. The scratch's
// floats are the plane's z interpolation of each voxel whatever the box, so a sample has the same
// bits either way.
inline void planChunkReads(ChunkEye* eyes, int count, int c0, int c1, int pass) {
    const int lanes = CastContext::lanes();
#if HWY_TARGET != HWY_SCALAR
    ScratchJob jobs[2 * PLANES_PER_PASS];
    int jobCount = 0;
    int jobOf[2][PLANES_PER_PASS];  // per eye and plane of the pass read from a scratch: its job
#endif
    int mFirst = PLANES_PER_PASS + pass, mLast = pass - 1;
    bool convex[2] = {false, false};
    for (int e = 0; e < count; ++e) {
        if (!eyes[e].live) {
            continue;
        }
        const CastContext& c = *eyes[e].c;
        const int uA = c0 * lanes, uB = std::min(c1 * lanes, c.p.width) - 1;
        // A packed chunk is no rectangle of pixels: it reads the volume.
        convex[e] = !c.packed && footprintIsConvex(c.e, c.p.pixelStride, c.v0, c.v0 + c.rows - 1, uA, uB);
        mFirst = std::min(mFirst, eyes[e].mFirst);
        mLast = std::max(mLast, eyes[e].mLast);
    }
    for (int m = mFirst; m <= mLast; ++m) {
        const int i = m - pass;
        int scratchEyes = 0, firstScratch = -1;
        long long ownAreas = 0;
        Footprint shared;
        for (int e = 0; e < count; ++e) {
            ChunkEye& eye = eyes[e];
            if (!eye.live || m < eye.mFirst || m > eye.mLast) {
                continue;
            }
            const CastContext& c = *eye.c;
            const int uA = c0 * lanes, uB = std::min(c1 * lanes, c.p.width) - 1;
            Footprint& fp = eye.planes.footprints[i];
            if (convex[e] && !chunkFootprint(c, uA, uB, m, fp)) {
                eye.planes.read[i] = ChunkRead::Skip;
                continue;
            }
            const bool compact = footprintArea(fp) <= SCRATCH_AREA * c.rows * (uB - uA + 1);
            eye.planes.read[i] = c.p.footprintScratch && HWY_TARGET != HWY_SCALAR && convex[e] && compact
                                     ? ChunkRead::Scratch
                                     : ChunkRead::Volume;
            if (eye.planes.read[i] == ChunkRead::Scratch) {
                shared = scratchEyes == 0 ? fp : footprintUnion(shared, fp);
                ownAreas += footprintArea(fp);
                firstScratch = firstScratch < 0 ? e : firstScratch;
                ++scratchEyes;
            }
        }
#if HWY_TARGET != HWY_SCALAR
        // One scratch when the union costs at most a quarter more than the eyes' own two.
        const bool share = scratchEyes == 2 && 4 * footprintArea(shared) <= 5 * ownAreas;
        for (int e = 0; e < count; ++e) {
            ChunkEye& eye = eyes[e];
            if (!eye.live || m < eye.mFirst || m > eye.mLast || eye.planes.read[i] != ChunkRead::Scratch) {
                continue;
            }
            if (share && e != firstScratch) {
                jobOf[e][i] = jobOf[firstScratch][i];
                continue;
            }
            jobOf[e][i] = jobCount;
            jobs[jobCount++] = {m, share ? shared : eye.planes.footprints[i], &eye.c->band};
        }
#else
        (void)firstScratch;
#endif
    }
#if HWY_TARGET != HWY_SCALAR
    buildScratchJobs(eyes[0].c->p, jobs, jobCount, pass);
    for (int e = 0; e < count; ++e) {
        ChunkEye& eye = eyes[e];
        for (int m = std::max(mFirst, eye.mFirst); eye.live && m <= std::min(mLast, eye.mLast); ++m) {
            const int i = m - pass;
            if (eye.planes.read[i] != ChunkRead::Scratch) {
                continue;
            }
            const ScratchJob& job = jobs[jobOf[e][i]];
            eye.planes.footprints[i] = job.fp;
            eye.planes.scratch[i] = job.owner->scratch[static_cast<std::size_t>(i)].data();
            if (job.fp.interior) {
                eye.planes.read[i] = ChunkRead::ScratchInterior;
            }
        }
    }
#endif
}

// Vector k of the band's row r walks planes [mBegin, mEnd] of the pass with its accumulators in
// registers.
// nxm1, nym1, nxm2i, nym1i, nxi: the volume's bounds as its samples clamp to them (nx - 1, ny - 1,
// nx - 2 but at least 0, ny - 1, nx), passed in so that they are set once a chunk, not a vector.
template <CastMode MODE>
HWY_INLINE void walkChunkVector(CastContext& c, const ChunkPlanes& planes, VF nxm1, VF nym1, VI nxm2i,
                                VI nym1i, VI nxi, int r, int k, int pass, int mBegin, int mEnd) {
    const DF df;
    const CastPlan& p = c.p;
    const BandState& band = c.band;
    const std::size_t at = c.at(r, k);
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
    [[maybe_unused]] bool narrow = false;  // and in one vector
#if HWY_TARGET != HWY_SCALAR
    {
        const DI di;
        const auto cell = [&](int m) HWY_ATTR {
            const VF cx =
                hn::Min(hn::Max(hn::MulAdd(hn::Set(df, static_cast<float>(m)), bx, ax), zero), nxm1);
            return hn::Min(truncateInRange(cx), nxm2i);
        };
        const VI first = cell(mBegin), last = cell(mEnd);
        int lo, hi;
        const int order =
            band.vecOrder[static_cast<std::size_t>(r) * c.rowVectors + static_cast<std::size_t>(k)];
        if (order != 0) {
            // Lanes in order: the extremes are the first and last lanes' (RaySetup-inl.h's laneOrder),
            // four lanes read instead of two reductions.
            const std::size_t end = hn::Lanes(di) - 1;
            const int f0 = hn::GetLane(first), fEnd = hn::ExtractLane(first, end);
            const int l0 = hn::GetLane(last), lEnd = hn::ExtractLane(last, end);
            lo = order > 0 ? std::min(f0, l0) : std::min(fEnd, lEnd);
            hi = order > 0 ? std::max(fEnd, lEnd) : std::max(f0, l0);
        } else {
            lo = hn::GetLane(hn::MinOfLanes(di, hn::Min(first, last)));
            hi = hn::GetLane(hn::MaxOfLanes(di, hn::Max(first, last)));
        }
        if (hi + 1 - lo <= 2 * CastContext::lanes() - 1) {
            xBase = lo;
            narrow = hi + 1 - lo <= CastContext::lanes() - 1;
        }
    }
#endif
    for (int m = mBegin; m <= mEnd; ++m) {
        const int i = m - pass;
        if (planes.read[i] == ChunkRead::Skip) {
            continue;
        }
        const VF mf = hn::Set(df, static_cast<float>(m));
        VF value;
        VF cx = hn::MulAdd(mf, bx, ax), cy = hn::MulAdd(mf, by, ay);
        // Where every crossing lies inside the volume the clamps would change nothing.
        if (planes.read[i] != ChunkRead::ScratchInterior) {
            cx = hn::Min(hn::Max(cx, zero), nxm1);
            cy = hn::Min(hn::Max(cy, zero), nym1);
        }
#if HWY_TARGET != HWY_SCALAR
        if (planes.read[i] == ChunkRead::Scratch || planes.read[i] == ChunkRead::ScratchInterior) {
            value = scratchSample(planes.scratch[i], planes.footprints[i], cx, cy, nxm2i, xBase, narrow);
        } else
#endif
        {
            value = volumeSample(p, m, cx, cy, nxm2i, nym1i, nxi);
        }
        accumulate<MODE>(p, value, inRange(mf, mLo, mHi), m, acc, acc2, weight);
    }
    storeAccumulators<MODE>(c.band, at, acc, acc2, weight);
}

// Which planes of the pass starting at `pass` the eye's chunk of columns of vectors [c0, c1) walks:
// those its vectors see, less what culling skips; false when none.
template <CastMode MODE>
bool chunkPassPlanes(ChunkEye& eye, int c0, int c1, int pass) {
    CastContext& c = *eye.c;
    const int passEnd = pass + PLANES_PER_PASS - 1;
    if (c.bandLo > c.bandHi || !visiblePlanes(c, 0, c.rows, c0, c1, pass, passEnd, eye.mFirst, eye.mLast)) {
        return false;
    }
    // (CULLABLE first: the other modes compile no culling.)
    eye.culling = CULLABLE<MODE> && c.culling;
    return !eye.culling || cullChunk<MODE>(c, c0, c1, eye.mFirst, eye.mLast);
}

// The eye's chunk's vectors walk their planes of the pass.
template <CastMode MODE>
void walkChunkPass(const ChunkEye& eye, int c0, int c1, int pass) {
    CastContext& c = *eye.c;
    // Locals: the accumulators' stores cannot alias them, so the loop keeps them in registers.
    const ChunkPlanes planes = eye.planes;
    const bool culling = eye.culling;
    const int mFirst = eye.mFirst, mLast = eye.mLast;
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
            walkChunkVector<MODE>(c, planes, nxm1, nym1, nxm2i, nym1i, nxi, r, k, pass, mBegin, mEnd);
        }
    }
}

// The chunk path over the bands of `count` eyes (one, or both eyes' same rows), PLANES_PER_PASS
// planes a pass: per pass and chunk, each eye's planes, their scratches (shared by the eyes where
// they can be), each eye's walk.
template <CastMode MODE>
void castChunks(CastContext* const* contexts, int count) {
    const int chunkVectors = std::max(1, CHUNK_PIXELS / CastContext::lanes());
    // The vectors any row of the bands fills (a packed band's rows hold their pixels first), and the
    // planes any of them sees.
    int bandVectors = 0;
    float bandLo = BIG, bandHi = -BIG;
    for (int e = 0; e < count; ++e) {
        const CastContext& c = *contexts[e];
        for (int r = 0; r < c.rows; ++r) {
            bandVectors = std::max(bandVectors, c.liveVectors(r));
        }
        if (c.bandLo <= c.bandHi) {
            bandLo = std::min(bandLo, c.bandLo);
            bandHi = std::max(bandHi, c.bandHi);
        }
    }
    // Chunk by chunk, its passes in turn: a chunk's ray tables (both eyes') stay in cache over its
    // passes (measured 2026-12-24: 17.5 ms a pair against 17.9 pass by pass, the rotated phantom).
    ChunkEye eyes[2];
    for (int c0 = 0; c0 < bandVectors; c0 += chunkVectors) {
        const int c1 = std::min(bandVectors, c0 + chunkVectors);
        for (int pass = static_cast<int>(bandLo); pass <= static_cast<int>(bandHi); pass += PLANES_PER_PASS) {
            bool any = false;
            for (int e = 0; e < count; ++e) {
                eyes[e].c = contexts[e];
                eyes[e].live = chunkPassPlanes<MODE>(eyes[e], c0, c1, pass);
                any = any || eyes[e].live;
            }
            if (!any) {
                continue;
            }
            planChunkReads(eyes, count, c0, c1, pass);
            for (int e = 0; e < count; ++e) {
                if (eyes[e].live) {
                    walkChunkPass<MODE>(eyes[e], c0, c1, pass);
                }
            }
        }
    }
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_CHUNK_PATH_INL_H_
