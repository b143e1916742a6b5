// Window culling (CastPlan::cullTiles), for both paths: before a pass, each vector of a row or chunk
// decides whether it may skip the pass's planes [mBegin, mEnd], where a bound on every sample it
// would add there cannot change what its lanes show. Minip lanes that skip to the top without a
// sample take the top (see CastPlan). Per Highway target (see CastContext-inl.h).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "render/cpu/CastPlan.hpp"
#include "render/cpu/TileExtremes.hpp"

#if defined(SLABCAST_RENDER_CPU_KERNEL_WINDOW_CULL_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SLABCAST_RENDER_CPU_KERNEL_WINDOW_CULL_INL_H_
#undef SLABCAST_RENDER_CPU_KERNEL_WINDOW_CULL_INL_H_
#else
#define SLABCAST_RENDER_CPU_KERNEL_WINDOW_CULL_INL_H_
#endif

#include <hwy/highway.h>

#include "render/cpu/kernel/CastContext-inl.h"
#include "render/cpu/kernel/ChunkFootprint-inl.h"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {

template <CastMode MODE>
constexpr bool CULLABLE =
    MODE == CastMode::MaxHu || MODE == CastMode::MinHu || MODE == CastMode::WeightedMaxDisplay;
// Mip bounds its samples from above (the tiles' greatest voxels), minip from below.
template <CastMode MODE>
constexpr bool BOUND_ABOVE = MODE != CastMode::MinHu;
template <CastMode MODE>
constexpr float NO_BOUND = BOUND_ABOVE<MODE> ? BIG : -BIG;  // cullBy on saturation alone

// The decision given one bound on every sample the vector would add on planes [mBegin, mEnd]:
// each lane compares it with its own maximum so far (cheaper than cullPass, and tighter).
template <CastMode MODE>
HWY_INLINE bool cullBy(const CastPlan& p, VF& acc, VF mLo, VF mHi, float bound, int mBegin, int mEnd) {
    if constexpr (!CULLABLE<MODE>) {
        return false;
    } else {
        const DF df;
        const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
        const VF floorV = hn::Set(df, p.cullFloor), topV = hn::Set(df, p.cullTop);
        const auto active = hn::And(hn::Le(mLo, hn::Set(df, static_cast<float>(mEnd))),
                                    hn::Ge(mHi, hn::Set(df, static_cast<float>(mBegin))));
        const VF b = hn::Set(df, bound);
        if constexpr (MODE == CastMode::WeightedMaxDisplay) {
            // A sample adds w_m g(v) <= (the pass's greatest w) g(bound), in the accumulator's
            // own float arithmetic (each step monotone), so skipping where that is at most a
            // lane's maximum leaves its maximum as it was, bit for bit.
            float w = 0;
            for (int m = mBegin; m <= mEnd; ++m) {
                w = std::max(w, p.mipWeight[static_cast<std::size_t>(m)]);
            }
            const VF g = hn::Min(hn::Max(hn::MulAdd(hn::Sub(b, hn::Set(df, p.level)), hn::Set(df, p.invWidth),
                                                    hn::Set(df, 0.5f)),
                                         zero),
                                 one);
            return hn::AllTrue(df, hn::Or(hn::Not(active), hn::Le(hn::Mul(hn::Set(df, w), g), acc)));
        } else if constexpr (MODE == CastMode::MaxHu) {
            const auto may = hn::Or(hn::Le(b, hn::Max(acc, floorV)), hn::Ge(acc, topV));
            return hn::AllTrue(df, hn::Or(hn::Not(active), may));
        } else {
            const auto may = hn::Or(hn::Ge(b, hn::Min(acc, topV)), hn::Le(acc, floorV));
            if (!hn::AllTrue(df, hn::Or(hn::Not(active), may))) {
                return false;
            }
            acc = hn::Min(acc, hn::IfThenElse(active, topV, hn::Set(df, BIG)));
            return true;
        }
    }
}

// The voxel box [i0, i1] x [j0, j1] spanned by the active lanes' crossings at planes mA and mB
// (the crossing is affine in m; clamped as the samples are), found by reductions over the lanes.
template <class M>
HWY_INLINE void laneBox(const CastPlan& p, M active, VF mA, VF mB, VF ax, VF bx, VF ay, VF by, int& i0,
                        int& i1, int& j0, int& j1) {
    const DF df;
    const VF zero = hn::Zero(df), big = hn::Set(df, BIG), negBig = hn::Set(df, -BIG);
    const VF nxm1 = hn::Set(df, static_cast<float>(p.nx - 1));
    const VF nym1 = hn::Set(df, static_cast<float>(p.ny - 1));
    const auto clampX = [&](VF m) HWY_ATTR { return hn::Min(hn::Max(hn::MulAdd(m, bx, ax), zero), nxm1); };
    const auto clampY = [&](VF m) HWY_ATTR { return hn::Min(hn::Max(hn::MulAdd(m, by, ay), zero), nym1); };
    const VF xA = clampX(mA), xB = clampX(mB), yA = clampY(mA), yB = clampY(mB);
    const auto lowest = [&](VF a, VF b) HWY_ATTR {
        return static_cast<int>(hn::GetLane(hn::MinOfLanes(df, hn::IfThenElse(active, hn::Min(a, b), big))));
    };
    const auto highest = [&](VF a, VF b) HWY_ATTR {
        return static_cast<int>(
            hn::GetLane(hn::MaxOfLanes(df, hn::IfThenElse(active, hn::Max(a, b), negBig))));
    };
    i0 = lowest(xA, xB), i1 = std::min(highest(xA, xB) + 1, p.nx - 1);
    j0 = lowest(yA, yB), j1 = std::min(highest(yA, yB) + 1, p.ny - 1);
}

// The fallback decision, from the tiles over the box of every active lane's samples (laneBox).
template <CastMode MODE>
HWY_INLINE bool cullPass(const CastPlan& p, VF& acc, VF mLo, VF mHi, VF ax, VF bx, VF ay, VF by, int mBegin,
                         int mEnd) {
    if constexpr (!CULLABLE<MODE>) {
        return false;
    } else {
        const DF df;
        const VF mA = hn::Set(df, static_cast<float>(mBegin)), mB = hn::Set(df, static_cast<float>(mEnd));
        const auto active = hn::And(hn::Le(mLo, mB), hn::Ge(mHi, mA));
        if (hn::AllFalse(df, active)) {
            return false;
        }
        float accLeast = 0, accMost = 0;
        if constexpr (MODE == CastMode::MaxHu) {
            accLeast = hn::GetLane(hn::MinOfLanes(df, hn::IfThenElse(active, acc, hn::Set(df, BIG))));
            if (accLeast >= p.cullTop) {
                return true;
            }
        } else if constexpr (MODE == CastMode::MinHu) {
            accMost = hn::GetLane(hn::MaxOfLanes(df, hn::IfThenElse(active, acc, hn::Set(df, -BIG))));
            if (accMost <= p.cullFloor) {
                return true;
            }
        }
        int i0, i1, j0, j1;
        laneBox(p, active, mA, mB, ax, bx, ay, by, i0, i1, j0, j1);
        const int k0 = p.sliceIndex0[static_cast<std::size_t>(mBegin)];
        const int k1 = p.sliceIndex1[static_cast<std::size_t>(mEnd)];
        if constexpr (MODE == CastMode::WeightedMaxDisplay) {
            return cullBy<MODE>(
                p, acc, mLo, mHi,
                static_cast<float>(p.cullTiles->greatest(i0, i1, j0, j1, k0, k1)) + CULL_MARGIN, mBegin,
                mEnd);
        } else if constexpr (MODE == CastMode::MaxHu) {
            const float bound =
                static_cast<float>(p.cullTiles->greatest(i0, i1, j0, j1, k0, k1)) + CULL_MARGIN;
            return bound <= std::max(accLeast, p.cullFloor);
        } else {
            const float bound = static_cast<float>(p.cullTiles->least(i0, i1, j0, j1, k0, k1)) - CULL_MARGIN;
            if (bound < std::min(accMost, p.cullTop)) {
                return false;
            }
            acc = hn::Min(acc, hn::IfThenElse(active, hn::Set(df, p.cullTop), hn::Set(df, BIG)));
            return true;
        }
    }
}

// cullPass for the vector at `at` of the band, its tables loaded.
template <CastMode MODE>
HWY_INLINE bool cullPassAt(const CastContext& c, VF& acc, VF mLo, VF mHi, std::size_t at, int mBegin,
                           int mEnd) {
    const DF df;
    const BandState& band = c.band;
    return cullPass<MODE>(c.p, acc, mLo, mHi, hn::LoadU(df, &band.ax[at]), hn::LoadU(df, &band.bx[at]),
                          hn::LoadU(df, &band.ay[at]), hn::LoadU(df, &band.by[at]), mBegin, mEnd);
}

// The voxel box [i0, i1] x [j0, j1] holding every sample of the vector at `at` on planes [mBegin,
// mEnd], from its first and last lanes' crossings alone: a row's pixels lie on a line, whose rays
// cross a plane on a line in the same order, so the lanes between lie between (clamped as the
// samples are, and a voxel wider each way for rounding). That holds where the end lanes' rays
// meet the box in front of the eye and every plane lies on one side of it (so that no ray's
// crossing is behind); false otherwise (then cullPass's reductions decide).
HWY_INLINE bool hullBox(const CastContext& c, std::size_t at, int liveLanes, int mBegin, int mEnd, int& i0,
                        int& i1, int& j0, int& j1) {
    const BandState& band = c.band;
    const std::size_t last = at + static_cast<std::size_t>(liveLanes - 1);
    if (!c.planesOnOneSide || liveLanes < 1 || !(band.mLo[at] <= band.mHi[at]) ||
        !(band.mLo[last] <= band.mHi[last])) {
        return false;
    }
    float xLo = BIG, xHi = -BIG, yLo = BIG, yHi = -BIG;
    for (const std::size_t lane : {at, last}) {
        for (const int m : {mBegin, mEnd}) {
            const float x = std::fma(static_cast<float>(m), band.bx[lane], band.ax[lane]);
            const float y = std::fma(static_cast<float>(m), band.by[lane], band.ay[lane]);
            xLo = std::min(xLo, x);
            xHi = std::max(xHi, x);
            yLo = std::min(yLo, y);
            yHi = std::max(yHi, y);
        }
    }
    const auto voxel = [](float v, int n) {
        return static_cast<int>(std::min(std::max(v, 0.0f), static_cast<float>(n - 1)));
    };
    const CastPlan& p = c.p;
    i0 = std::max(voxel(xLo, p.nx) - 1, 0);
    i1 = std::min(voxel(xHi, p.nx) + 2, p.nx - 1);
    j0 = std::max(voxel(yLo, p.ny) - 1, 0);
    j1 = std::min(voxel(yHi, p.ny) + 2, p.ny - 1);
    return true;
}

// The brick skip alone (no window culling: cullFloor -inf, cullTop +inf), where a lane without a
// sample never skips.
inline bool skipOnly(const CastPlan& p) {
    return p.brickSkip && p.cullFloor == -INFINITY && p.cullTop == INFINITY;
}

// The brick skip alone probes each pass of a band: once SKIP_PROBES vectors (at least a row's
// worth) were tested against the tiles in the pass and fewer than one in SKIP_LEAST_SHARE of them
// skipped, the rest of the pass walks untested. A test costs a fair share of a walk of the pass,
// and where a ray seldom passes its maximum (CT noise keeps a tile's greatest voxel above a
// soft-tissue ray's maximum) the tests find next to nothing (server/render/README.md's table);
// probing again each pass keeps the skip where rays do pass their maxima (after bone, say). Each
// band decides from its own data, so the images are the same either way.
constexpr std::int64_t SKIP_LEAST_SHARE = 16;
constexpr std::int64_t SKIP_PROBES = 32;

// True when the band's vectors walk the pass of planes [mFirst, ...] without a test: the brick skip
// alone in the band's first pass (no lane has a sample yet, so none can skip), or after the pass's
// probe found too little. This call's `vectors` are then cleared in skipVector.
inline bool skipNotTested(CastContext& c, int mFirst, int vectors) {
    if (!skipOnly(c.p)) {
        return false;
    }
    const int pass = (mFirst - static_cast<int>(c.bandLo)) / PLANES_PER_PASS;
    if (pass != c.skipPass) {
        c.skipPass = pass;
        c.passProbed0 = c.probed;
        c.passCulled0 = c.culled;
        c.passUntested = false;
    }
    const std::int64_t probed = c.probed - c.passProbed0, culled = c.culled - c.passCulled0;
    if (!c.passUntested && probed >= std::max<std::int64_t>(c.rowVectors, SKIP_PROBES) &&
        culled * SKIP_LEAST_SHARE < probed) {
        c.passUntested = true;
    }
    if (pass == 0 || c.passUntested) {
        c.band.skipVector.assign(static_cast<std::size_t>(vectors), 0);
        return true;
    }
    return false;
}

// Whether the brick skip alone cannot let the vector skip planes [mBegin, mEnd]: some lane seeing
// them has no sample yet (cheaper than the tiles' test, and every vector's answer in its first pass).
template <CastMode MODE>
HWY_INLINE bool cannotSkip(const CastContext& c, VF acc, VF mLo, VF mHi, int mBegin, int mEnd) {
    if constexpr (MODE == CastMode::MaxHu || MODE == CastMode::MinHu) {
        if (!skipOnly(c.p)) {
            return false;
        }
        const DF df;
        const auto active = hn::And(hn::Le(mLo, hn::Set(df, static_cast<float>(mEnd))),
                                    hn::Ge(mHi, hn::Set(df, static_cast<float>(mBegin))));
        const auto empty =
            MODE == CastMode::MaxHu ? hn::Le(acc, hn::Set(df, -1.0e29f)) : hn::Ge(acc, hn::Set(df, 1.0e29f));
        return !hn::AllFalse(df, hn::And(active, empty));
    } else {
        return false;
    }
}

// Whether no tile of a map lies wholly at or below the window's bottom (mip; at or above its top
// for minip): then a row or chunk tests only its lanes' saturation (no box, no bound), though a
// lane's maximum so far could still let it skip. What keeps culling nearly free where the window
// hides nothing (the lung window's bottom is below air). Never with the brick skip, whose point
// is the test against each lane's maximum (minimum) so far.
template <CastMode MODE>
bool hidesNothing(const CastPlan& p, const std::vector<float>& map) {
    if (p.brickSkip) {
        return false;
    }
    if constexpr (BOUND_ABOVE<MODE>) {
        return *std::min_element(map.begin(), map.end()) > p.cullFloor;
    } else {
        return *std::max_element(map.begin(), map.end()) < p.cullTop;
    }
}

// A map of tile bounds (TileExtremes::tileBounds): origin tile (tx0, ty0), rows `row` tiles wide
// and `rows` high.
struct BoundsMap {
    const float* bounds = nullptr;
    int tx0 = 0, ty0 = 0, row = 0, rows = 0;
};

// The extreme of a map over the tiles of voxels [i0, i1] x [j0, j1], clipped to the map (which
// holds every sample already).
template <CastMode MODE>
HWY_INLINE float mapBound(const BoundsMap& map, int i0, int i1, int j0, int j1) {
    constexpr int S = TileExtremes::TILE_SHIFT;
    const int ax0 = std::max((i0 >> S) - map.tx0, 0), ax1 = std::min((i1 >> S) - map.tx0, map.row - 1);
    const int ay0 = std::max((j0 >> S) - map.ty0, 0), ay1 = std::min((j1 >> S) - map.ty0, map.rows - 1);
    float bound = BOUND_ABOVE<MODE> ? -BIG : BIG;
    for (int ty = ay0; ty <= ay1; ++ty) {
        const float* row = map.bounds + static_cast<std::size_t>(ty) * map.row;
        for (int tx = ax0; tx <= ax1; ++tx) {
            bound = BOUND_ABOVE<MODE> ? std::max(bound, row[tx]) : std::min(bound, row[tx]);
        }
    }
    return bound;
}

// The row path's culling keeps its last row's bounds: the tile rows and slices they are over (this
// call's only: another render may have other tiles), and whether they hide nothing.
struct RowBoundsCache {
    int key[4] = {-1, -1, -1, -1};
    bool saturationOnly = false;
};

// The plane range [mFirst, mLast] of the vectors of row r that do not skip, narrowed in place; the
// voxels [buildLo, buildHi] those vectors read, for the plane rows; band.skipVector per vector.
// The row's vectors decide from the row's tiles' bounds over the rows and slices of its planes, so
// that a row whose every vector skips the pass builds none of its plane rows (and the others only
// the planes and voxels they walk). False when every vector skips.
template <CastMode MODE>
bool cullRow(CastContext& c, RowBoundsCache& cache, int r, int& mFirst, int& mLast, int& buildLo,
             int& buildHi) {
    const DF df;
    const CastPlan& p = c.p;
    BandState& band = c.band;
    const int lanes = CastContext::lanes();
    const std::size_t row0 = c.at(r, 0);
    const auto rowOf = [&](int m) {
        return std::min(std::max(std::fma(static_cast<float>(m), band.by[row0], band.ay[row0]), 0.0f),
                        static_cast<float>(p.ny - 1));
    };
    const float yA = std::min(rowOf(mFirst), rowOf(mLast));
    const float yB = std::max(rowOf(mFirst), rowOf(mLast));
    const int tyA = static_cast<int>(yA) >> TileExtremes::TILE_SHIFT;
    const int tyB = std::min(static_cast<int>(yB) + 1, p.ny - 1) >> TileExtremes::TILE_SHIFT;
    const int tilesX = p.cullTiles->tilesX();
    const int k0 = p.sliceIndex0[static_cast<std::size_t>(mFirst)];
    const int k1 = p.sliceIndex1[static_cast<std::size_t>(mLast)];
    if (skipNotTested(c, mFirst, c.rowVectors)) {
        return true;
    }
    // Neighbouring rows of a pass mostly share their tile rows and slices.
    if (tyA != cache.key[0] || tyB != cache.key[1] || k0 != cache.key[2] || k1 != cache.key[3]) {
        band.tileBounds.resize(static_cast<std::size_t>(tilesX));
        p.cullTiles->tileBounds(BOUND_ABOVE<MODE>, 0, tilesX - 1, tyA, tyB, k0, k1, CULL_MARGIN,
                                band.tileBounds.data(), true);
        cache.saturationOnly = hidesNothing<MODE>(p, band.tileBounds);
        cache.key[0] = tyA;
        cache.key[1] = tyB;
        cache.key[2] = k0;
        cache.key[3] = k1;
    }
    const BoundsMap map{band.tileBounds.data(), 0, 0, tilesX, 1};
    band.skipVector.assign(static_cast<std::size_t>(c.rowVectors), 0);
    int liveFirst = mLast + 1, liveLast = mFirst - 1;
    int liveLo = p.nx - 1, liveHi = 0;  // the live vectors' voxels (hullBox), for the build
    for (int k = 0; k < c.liveVectors(r); ++k) {
        int mBegin, mEnd;
        const std::size_t at = row0 + static_cast<std::size_t>(k) * lanes;
        if (!visiblePlanes(c, r, r + 1, k, k + 1, mFirst, mLast, mBegin, mEnd)) {
            band.skipVector[static_cast<std::size_t>(k)] = 1;
            continue;
        }
        ++c.tested;
        VF acc = hn::LoadU(df, &band.acc[at]);
        const VF mLo = hn::LoadU(df, &band.mLo[at]), mHi = hn::LoadU(df, &band.mHi[at]);
        int i0, i1, j0, j1;
        const bool tests = !cannotSkip<MODE>(c, acc, mLo, mHi, mBegin, mEnd);
        c.probed += tests ? 1 : 0;
        const bool boxed =
            tests && !cache.saturationOnly &&
            hullBox(c, at, std::min(lanes, c.rowPixels(r) - k * lanes), mBegin, mEnd, i0, i1, j0, j1);
        const bool skip =
            !tests                 ? false
            : cache.saturationOnly ? cullBy<MODE>(p, acc, mLo, mHi, NO_BOUND<MODE>, mBegin, mEnd)
            : boxed ? cullBy<MODE>(p, acc, mLo, mHi, mapBound<MODE>(map, i0, i1, 0, 0), mBegin, mEnd)
                    : cullPassAt<MODE>(c, acc, mLo, mHi, at, mBegin, mEnd);
        if (skip) {
            band.skipVector[static_cast<std::size_t>(k)] = 1;
            hn::StoreU(acc, df, &band.acc[at]);
            ++c.culled;
            continue;
        }
        liveFirst = std::min(liveFirst, mBegin);
        liveLast = std::max(liveLast, mEnd);
        liveLo = boxed ? std::min(liveLo, i0) : 0;
        liveHi = boxed ? std::max(liveHi, i1) : p.nx - 1;
    }
    if (liveFirst > liveLast) {
        return false;
    }
    mFirst = liveFirst;
    mLast = liveLast;
    buildLo = liveLo;
    buildHi = liveHi;
    return true;
}

// A convex chunk's samples on planes [mFirst, mLast] lie in the bounding box of its footprints on
// the two (each crossing is affine in m): one map of tile bounds over it (into band.tileBounds) for
// the lanes' tests; false for other chunks, which test each vector's box.
template <CastMode MODE>
bool chunkBoundsMap(CastContext& c, int c0, int c1, int mFirst, int mLast, BoundsMap& map) {
    const CastPlan& p = c.p;
    const int lanes = CastContext::lanes();
    const int ua = c0 * lanes, ub = std::min(c1 * lanes, p.width) - 1;
    Footprint fa, fb;
    if (c.packed || !footprintIsConvex(c.e, p.pixelStride, c.v0, c.v0 + c.rows - 1, ua, ub) ||
        !chunkFootprint(c, ua, ub, mFirst, fa) || !chunkFootprint(c, ua, ub, mLast, fb)) {
        return false;
    }
    constexpr int S = TileExtremes::TILE_SHIFT;
    map.tx0 = std::min(fa.x0, fb.x0) >> S;
    map.ty0 = std::min(fa.y0, fb.y0) >> S;
    const int tx1 = std::min(std::max(fa.x1, fb.x1) + 1, p.nx - 1) >> S;
    const int ty1 = std::min(std::max(fa.y1, fb.y1) + 1, p.ny - 1) >> S;
    map.row = tx1 - map.tx0 + 1;
    map.rows = ty1 - map.ty0 + 1;
    c.band.tileBounds.resize(static_cast<std::size_t>(map.row * map.rows));
    p.cullTiles->tileBounds(
        BOUND_ABOVE<MODE>, map.tx0, tx1, map.ty0, ty1, p.sliceIndex0[static_cast<std::size_t>(mFirst)],
        p.sliceIndex1[static_cast<std::size_t>(mLast)], CULL_MARGIN, c.band.tileBounds.data());
    map.bounds = c.band.tileBounds.data();
    return true;
}

// Whether vector k of row r, visible on planes [mBegin, mEnd] of chunk planes [mFirst, mLast],
// skips them: by saturation alone, the chunk's map or the tiles over its box (hullBox), or
// cullPass. A skipping vector's accumulator is stored (minip may have taken the top) and counted.
template <CastMode MODE>
HWY_INLINE bool cullChunkVector(CastContext& c, const BoundsMap* map, bool saturationOnly, int r, int k,
                                int mFirst, int mLast, int mBegin, int mEnd) {
    const DF df;
    const CastPlan& p = c.p;
    BandState& band = c.band;
    const int lanes = CastContext::lanes();
    const std::size_t at = c.at(r, k);
    ++c.tested;
    VF acc = hn::LoadU(df, &band.acc[at]);
    const VF mLo = hn::LoadU(df, &band.mLo[at]), mHi = hn::LoadU(df, &band.mHi[at]);
    if (cannotSkip<MODE>(c, acc, mLo, mHi, mBegin, mEnd)) {
        return false;
    }
    ++c.probed;
    int i0, i1, j0, j1;
    bool skip;
    if (saturationOnly) {
        skip = cullBy<MODE>(p, acc, mLo, mHi, NO_BOUND<MODE>, mBegin, mEnd);
    } else if (hullBox(c, at, std::min(lanes, c.rowPixels(r) - k * lanes), mBegin, mEnd, i0, i1, j0, j1)) {
        const int k0 = p.sliceIndex0[static_cast<std::size_t>(mFirst)];
        const int k1 = p.sliceIndex1[static_cast<std::size_t>(mLast)];
        const float bound =
            map != nullptr ? mapBound<MODE>(*map, i0, i1, j0, j1)
            : BOUND_ABOVE<MODE>
                ? static_cast<float>(p.cullTiles->greatest(i0, i1, j0, j1, k0, k1)) + CULL_MARGIN
                : static_cast<float>(p.cullTiles->least(i0, i1, j0, j1, k0, k1)) - CULL_MARGIN;
        skip = cullBy<MODE>(p, acc, mLo, mHi, bound, mBegin, mEnd);
    } else {
        skip = cullPassAt<MODE>(c, acc, mLo, mHi, at, mBegin, mEnd);
    }
    if (skip) {
        hn::StoreU(acc, df, &band.acc[at]);
        ++c.culled;
    }
    return skip;
}

// The chunk path's culling (columns of vectors [c0, c1) of every row): the chunk's vectors decide
// first, so that a chunk whose every vector skips the pass builds no scratch (and the others only
// the planes they walk). Narrows [mFirst, mLast] to the planes of the vectors that do not skip
// (band.skipVector, rows x (c1 - c0)); false when every vector skips.
template <CastMode MODE>
bool cullChunk(CastContext& c, int c0, int c1, int& mFirst, int& mLast) {
    BandState& band = c.band;
    const int chunkWidth = c1 - c0;
    if (skipNotTested(c, mFirst, c.rows * chunkWidth)) {
        return true;
    }
    BoundsMap map;
    const bool mapped = chunkBoundsMap<MODE>(c, c0, c1, mFirst, mLast, map);
    const bool saturationOnly = mapped && hidesNothing<MODE>(c.p, band.tileBounds);
    band.skipVector.assign(static_cast<std::size_t>(c.rows * chunkWidth), 0);
    int liveFirst = mLast + 1, liveLast = mFirst - 1;
    for (int r = 0; r < c.rows; ++r) {
        for (int k = c0; k < c1; ++k) {
            int mBegin, mEnd;
            const bool skip = !visiblePlanes(c, r, r + 1, k, k + 1, mFirst, mLast, mBegin, mEnd) ||
                              cullChunkVector<MODE>(c, mapped ? &map : nullptr, saturationOnly, r, k, mFirst,
                                                    mLast, mBegin, mEnd);
            if (skip) {
                band.skipVector[static_cast<std::size_t>(r * chunkWidth + k - c0)] = 1;
                continue;
            }
            liveFirst = std::min(liveFirst, mBegin);
            liveLast = std::max(liveLast, mEnd);
        }
    }
    if (liveFirst > liveLast) {
        return false;
    }
    mFirst = liveFirst;
    mLast = liveLast;
    return true;
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_WINDOW_CULL_INL_H_
