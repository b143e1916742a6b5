// The rows-along-x path (CastPlan::rowsAlongX: no rotation, or about x only): every lane of a row
// crosses plane m at the same y, so the row's y and z interpolation is one float row of the plane,
// built once with contiguous loads and shared by the row's vectors, which then take two neighbours
// from it (in L1) instead of four pairs from the volume. Per Highway target (see CastContext-inl.h).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "render/cpu/CastPlan.hpp"

#if defined(SLABCAST_RENDER_CPU_KERNEL_ROW_PATH_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SLABCAST_RENDER_CPU_KERNEL_ROW_PATH_INL_H_
#undef SLABCAST_RENDER_CPU_KERNEL_ROW_PATH_INL_H_
#else
#define SLABCAST_RENDER_CPU_KERNEL_ROW_PATH_INL_H_
#endif

#include <hwy/highway.h>

#include "render/cpu/kernel/Accumulate-inl.h"
#include "render/cpu/kernel/CastContext-inl.h"
#include "render/cpu/kernel/WindowCull-inl.h"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {

// Floats of one plane row in band.planeRows: the row, a copy of the last voxel, and
// WINDOW_REGISTERS vectors of padding that a vector's window (walkWindow) may load past the row's
// end (never selected: its lanes' indices stay in the row).
inline std::size_t planeRowLength(const CastPlan& p) {
    return static_cast<std::size_t>(p.nx) + 1 +
           WINDOW_REGISTERS * static_cast<std::size_t>(CastContext::lanes());
}

// Row r's plane rows for planes [mFirst, mLast] of the pass starting at `pass`, over voxels
// [buildLo, buildHi]: the same float arithmetic as the vector path, cy = clamp(ay + m by).
inline void buildPlaneRows(CastContext& c, int r, int pass, int mFirst, int mLast, int buildLo, int buildHi) {
    const DF df;
    const DI di;
    const hn::Rebind<int16_t, DF> d16;
    const int lanes = CastContext::lanes();
    const CastPlan& p = c.p;
    const std::size_t row0 = c.at(r, 0), rowLength = planeRowLength(p);
    const float ayRow = c.band.ay[row0], byRow = c.band.by[row0];
    const auto load = [&](const int16_t* q)
                          HWY_ATTR { return hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(d16, q))); };
    for (int m = mFirst; m <= mLast; ++m) {
        const float cy = std::min(std::max(std::fma(static_cast<float>(m), byRow, ayRow), 0.0f),
                                  static_cast<float>(p.ny - 1));
        const int j0 = static_cast<int>(cy);
        const int j1 = std::min(j0 + 1, p.ny - 1);
        const float fy = cy - static_cast<float>(j0);
        const float fz = p.sliceWeight[static_cast<std::size_t>(m)];
        const int16_t* s0 = p.voxels + p.slice0[static_cast<std::size_t>(m)];
        const int16_t* s1 = p.voxels + p.slice1[static_cast<std::size_t>(m)];
        const int16_t* a0 = s0 + static_cast<std::size_t>(j0) * p.nx;
        const int16_t* a1 = s0 + static_cast<std::size_t>(j1) * p.nx;
        const int16_t* b0 = s1 + static_cast<std::size_t>(j0) * p.nx;
        const int16_t* b1 = s1 + static_cast<std::size_t>(j1) * p.nx;
        float* HWY_RESTRICT built = &c.band.planeRows[static_cast<std::size_t>(m - pass) * rowLength];
        const VF fyv = hn::Set(df, fy), fzv = hn::Set(df, fz);
        int i = buildLo;
        for (; i + lanes <= buildHi + 1; i += lanes) {
            const VF top = load(a0 + i);
            VF value = hn::MulAdd(fyv, hn::Sub(load(a1 + i), top), top);
            if (fz != 0.0f) {
                const VF top1 = load(b0 + i);
                const VF upper = hn::MulAdd(fyv, hn::Sub(load(b1 + i), top1), top1);
                value = hn::MulAdd(fzv, hn::Sub(upper, value), value);
            }
            hn::StoreU(value, df, built + i);
        }
        // The tail with the vectors' own MulAdd (one lane): an FMA where the target has one, a
        // multiply and an add where it has not (SSE4), so that a voxel's float is the same whether
        // it falls in a vector or the tail. Culling narrows [buildLo, buildHi], and the brick skip
        // must leave the samples of the vectors that do not skip as they were, bit for bit.
        const hn::CappedTag<float, 1> d1;
        const auto lerp = [&](float w, float from, float to) HWY_ATTR {
            return hn::MulAdd(hn::Set(d1, w), hn::Set(d1, to - from), hn::Set(d1, from));
        };
        for (; i <= buildHi; ++i) {
            const float top = a0[i];
            auto value = lerp(fy, top, a1[i]);
            if (fz != 0.0f) {
                const auto upper = lerp(fy, b0[i], b1[i]);
                value = hn::MulAdd(hn::Set(d1, fz), hn::Sub(upper, value), value);
            }
            built[i] = hn::GetLane(value);
        }
        built[p.nx] = built[p.nx - 1];
    }
}

// A lane's cell on plane mf: its voxel i0 (<= nx - 2, so that i0 + 1 exists) and weight fx.
// nxm1, nxm2i: nx - 1 and nx - 2 (at least 0), set once a row (castRowPass), not once a vector.
HWY_INLINE VI cellOf(VF nxm1, VI nxm2i, VF mf, VF ax, VF bx, VF& fx) {
    const DF df;
    const VF cx = hn::Min(hn::Max(hn::MulAdd(mf, bx, ax), hn::Zero(df)), nxm1);
    const VI i0 = hn::Min(truncateInRange(cx), nxm2i);
    fx = hn::Sub(cx, hn::ConvertTo(df, i0));
    return i0;
}

// A vector's walk of its planes [mBegin, mEnd] of a pass: its tables, accumulators and where its
// plane rows are.
struct RowWalk {
    const float* planeRows;  // the pass's first plane row
    std::size_t rowLength;   // floats from one plane row to the next
    int pass;                // the pass's first plane
    int mBegin, mEnd;
};

// The pass's planes with the row's floats base .. base + K lanes - 1 in K registers: a lane's float
// i comes from register i / lanes by a lookup of i % lanes.
template <CastMode MODE, int K>
HWY_INLINE void walkWindow(const CastPlan& p, const RowWalk& w, VF nxm1, VI nxm2i, int base, VF ax, VF bx,
                           VF mLo, VF mHi, VF& acc, VF& acc2, VF& weight) {
    const DF df;
    const DI di;
    const int lanes = CastContext::lanes();
    const VI baseV = hn::Set(di, base), laneMask = hn::Set(di, lanes - 1);
    for (int m = w.mBegin; m <= w.mEnd; ++m) {
        const VF mf = hn::Set(df, static_cast<float>(m));
        VF fx;
        const VI index = hn::Sub(cellOf(nxm1, nxm2i, mf, ax, bx, fx), baseV);
        const float* from =
            w.planeRows + static_cast<std::size_t>(m - w.pass) * w.rowLength + static_cast<std::size_t>(base);
        VF table[K];
        for (int t = 0; t < K; ++t) {
            table[t] = hn::LoadU(df, from + t * lanes);
        }
        const auto pick = [&](VI i) HWY_ATTR {
            const auto in = hn::IndicesFromVec(df, hn::And(i, laneMask));
            VF v = hn::TableLookupLanes(table[0], in);
            for (int t = 1; t < K; ++t) {
                v = hn::IfThenElse(hn::RebindMask(df, hn::Gt(i, hn::Set(di, t * lanes - 1))),
                                   hn::TableLookupLanes(table[t], in), v);
            }
            return v;
        };
        const VF a = pick(index);
        const VF b = pick(hn::Add(index, hn::Set(di, 1)));
        accumulate<MODE>(p, hn::MulAdd(fx, hn::Sub(b, a), a), inRange(mf, mLo, mHi), m, acc, acc2, weight);
    }
}

// The pass's planes with each lane's two neighbours gathered from its plane row.
template <CastMode MODE>
HWY_INLINE void walkGathering(const CastPlan& p, const RowWalk& w, VF nxm1, VI nxm2i, VF ax, VF bx, VF mLo,
                              VF mHi, VF& acc, VF& acc2, VF& weight) {
    const DF df;
    const DI di;
    for (int m = w.mBegin; m <= w.mEnd; ++m) {
        const VF mf = hn::Set(df, static_cast<float>(m));
        VF fx;
        const VI i0 = cellOf(nxm1, nxm2i, mf, ax, bx, fx);
        const float* planeRow = w.planeRows + static_cast<std::size_t>(m - w.pass) * w.rowLength;
        const VF a = hn::GatherIndex(df, planeRow, i0);
        const VF b = hn::GatherIndex(df, planeRow, hn::Add(i0, hn::Set(di, 1)));
        accumulate<MODE>(p, hn::MulAdd(fx, hn::Sub(b, a), a), inRange(mf, mLo, mHi), m, acc, acc2, weight);
    }
}

// Vector k of row r walks planes [w.mBegin, w.mEnd] of the pass from the row's plane rows.
template <CastMode MODE>
HWY_INLINE void walkRowVector(CastContext& c, const RowWalk& w, VF nxm1, VI nxm2i, int r, int k) {
    const DF df;
    const int lanes = CastContext::lanes();
    const CastPlan& p = c.p;
    const std::size_t at = c.at(r, k);
    const VF ax = hn::LoadU(df, &c.band.ax[at]), bx = hn::LoadU(df, &c.band.bx[at]);
    const VF mLo = hn::LoadU(df, &c.band.mLo[at]), mHi = hn::LoadU(df, &c.band.mHi[at]);
    VF acc, acc2, weight;
    loadAccumulators(c.band, at, acc, acc2, weight);
    // Where the vector's cells (i0 and i0 + 1 of every lane, on every plane of the pass) fit in 2
    // (or WINDOW_REGISTERS) vectors of the row from some `base`, its two neighbours are picked from
    // those registers by a lane permutation: the same floats as a gather's (bit for bit), at a
    // fraction of its cost (a 16-lane gather is the kernel's dearest instruction). Each lane's i0 is
    // monotone in m, so its least and greatest over the pass are at mBegin and mEnd.
    int base = 0, span = 1 << 30;
#if HWY_TARGET != HWY_SCALAR
    {
        const DI di;
        VF unused;
        const VI first = cellOf(nxm1, nxm2i, hn::Set(df, static_cast<float>(w.mBegin)), ax, bx, unused);
        const VI last = cellOf(nxm1, nxm2i, hn::Set(df, static_cast<float>(w.mEnd)), ax, bx, unused);
        // Only the lanes that hold pixels: a packed row's last vector has empty lanes past them
        // (tables 0, so i0 0), which would stretch its window.
        const auto filled =
            hn::FirstN(di, static_cast<std::size_t>(std::min(lanes, c.rowPixels(r) - k * lanes)));
        base =
            hn::GetLane(hn::MinOfLanes(di, hn::IfThenElse(filled, hn::Min(first, last), hn::Set(di, p.nx))));
        span = hn::GetLane(hn::MaxOfLanes(di, hn::IfThenElse(filled, hn::Max(first, last), hn::Set(di, 0)))) +
               2 - base;
    }
#endif
    if (span <= 2 * lanes) {
        walkWindow<MODE, 2>(p, w, nxm1, nxm2i, base, ax, bx, mLo, mHi, acc, acc2, weight);
    } else if (span <= WINDOW_REGISTERS * lanes) {
        walkWindow<MODE, WINDOW_REGISTERS>(p, w, nxm1, nxm2i, base, ax, bx, mLo, mHi, acc, acc2, weight);
    } else {
        walkGathering<MODE>(p, w, nxm1, nxm2i, ax, bx, mLo, mHi, acc, acc2, weight);
    }
    storeAccumulators<MODE>(c.band, at, acc, acc2, weight);
}

// Row r's part of the pass starting at `pass`: its vectors' culling, its plane rows, its vectors'
// walks.
template <CastMode MODE>
void castRowPass(CastContext& c, RowBoundsCache& cache, int r, int pass) {
    const int passEnd = pass + PLANES_PER_PASS - 1;
    int mFirst, mLast;
    if (!visiblePlanes(c, r, r + 1, 0, c.liveVectors(r), pass, passEnd, mFirst, mLast)) {
        return;
    }
    int buildLo = 0, buildHi = c.p.nx - 1;  // the row's voxels a plane row is built over
    // (CULLABLE first: the other modes compile no culling.)
    const bool culling = CULLABLE<MODE> && c.culling;
    if (culling) {
        if (!cullRow<MODE>(c, cache, r, mFirst, mLast, buildLo, buildHi)) {
            return;
        }
    } else if (c.packed || c.p.pixelStride > 1) {
        // A sparse row's lanes read only the voxels between its first and last lanes' crossings
        // (hullBox): its plane rows are built over those alone.
        int i0, i1, j0, j1;
        if (hullBox(c, c.at(r, 0), c.rowPixels(r), mFirst, mLast, i0, i1, j0, j1)) {
            buildLo = i0;
            buildHi = i1;
        }
    }
    buildPlaneRows(c, r, pass, mFirst, mLast, buildLo, buildHi);
    RowWalk w{c.band.planeRows.data(), planeRowLength(c.p), pass, 0, 0};
    const VF nxm1 = hn::Set(DF(), static_cast<float>(c.p.nx - 1));
    const VI nxm2i = hn::Set(DI(), std::max(c.p.nx - 2, 0));
    for (int k = 0; k < c.liveVectors(r); ++k) {
        if ((culling && c.band.skipVector[static_cast<std::size_t>(k)] != 0) ||
            !visiblePlanes(c, r, r + 1, k, k + 1, mFirst, mLast, w.mBegin, w.mEnd)) {
            continue;
        }
        walkRowVector<MODE>(c, w, nxm1, nxm2i, r, k);
    }
}

// The row path over the band's plane range, PLANES_PER_PASS planes a pass.
template <CastMode MODE>
void castRowsAlongX(CastContext& c) {
    c.band.planeRows.resize(planeRowLength(c.p) * PLANES_PER_PASS);
    RowBoundsCache cache;
    for (int pass = static_cast<int>(c.bandLo); pass <= static_cast<int>(c.bandHi); pass += PLANES_PER_PASS) {
        for (int r = 0; r < c.rows; ++r) {
            castRowPass<MODE>(c, cache, r, pass);
        }
    }
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_ROW_PATH_INL_H_
