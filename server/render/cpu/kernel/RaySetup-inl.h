// The kernel's set-up (castRowsMode, CastRows-inl.h): a cast mask's rows packed into their first
// lanes, then each pixel's ray tables, plane range and starting accumulators in the BandState, and
// each vector's union of its lanes' plane ranges. Per Highway target (see CastContext-inl.h).

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "render/cpu/CastPlan.hpp"

#if defined(SLABCAST_RENDER_CPU_KERNEL_RAY_SETUP_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SLABCAST_RENDER_CPU_KERNEL_RAY_SETUP_INL_H_
#undef SLABCAST_RENDER_CPU_KERNEL_RAY_SETUP_INL_H_
#else
#define SLABCAST_RENDER_CPU_KERNEL_RAY_SETUP_INL_H_
#endif

#include <hwy/highway.h>

#include "render/cpu/kernel/Accumulate-inl.h"
#include "render/cpu/kernel/CastContext-inl.h"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {

// The m interval where lo <= a + m b <= hi, per lane ([BIG, -BIG] when empty).
HWY_INLINE void axisRange(VF a, VF b, VF lo, VF hi, VF& mLo, VF& mHi) {
    const DF d;
    const VF inv = hn::Div(hn::Set(d, 1.0f), b);
    const VF t1 = hn::Mul(hn::Sub(lo, a), inv);
    const VF t2 = hn::Mul(hn::Sub(hi, a), inv);
    const auto flat = hn::Eq(b, hn::Zero(d));
    const auto inside = hn::And(hn::Ge(a, lo), hn::Le(a, hi));
    const VF big = hn::Set(d, BIG), negBig = hn::Set(d, -BIG);
    mLo = hn::IfThenElse(flat, hn::IfThenElse(inside, negBig, big), hn::Min(t1, t2));
    mHi = hn::IfThenElse(flat, hn::IfThenElse(inside, big, negBig), hn::Max(t1, t2));
}

// A cast mask packs each row's flagged pixels into its first lanes, so that a sparse cast costs
// the pixels it casts, not every vector they touch (16 lanes on AVX-512: measured 0.15 of the
// pixels flagged in 0.39 of the vectors on a 512x512 refined mip). Lane l of packed vector k is
// then pixel columns[k lanes + l] of the row, with the same ray arithmetic as unpacked.
inline void packCastMask(CastContext& c, const std::uint8_t* castMask) {
    BandState& band = c.band;
    band.columns.resize(c.stride * c.rows);
    band.counts.resize(static_cast<std::size_t>(c.rows));
    for (int r = 0; r < c.rows; ++r) {
        const std::uint8_t* flags = castMask + static_cast<std::size_t>(c.v0 + r) * c.p.width;
        int32_t* cols = &band.columns[static_cast<std::size_t>(r) * c.stride];
        // A vector of flags at a time: each vector's flagged columns compressed to the front and
        // stored whole (its tail is overwritten next, and n + lanes <= u + lanes <= stride keeps
        // the store in the row). The scalar loop cost 0.07 of a refined N = 9 pair.
        int n = 0, u = 0;
#if HWY_TARGET != HWY_SCALAR
        const DI di;
        const hn::Rebind<std::uint8_t, DI> d8;
        const int lanes = CastContext::lanes();
        for (; u + lanes <= c.p.width; u += lanes) {
            const auto flagged = hn::Ne(hn::PromoteTo(di, hn::LoadU(d8, flags + u)), hn::Zero(di));
            hn::StoreU(hn::Compress(hn::Iota(di, u), flagged), di, cols + n);
            n += static_cast<int>(hn::CountTrue(di, flagged));
        }
#endif
        for (; u < c.p.width; ++u) {
            cols[n] = u;
            n += flags[u] != 0 ? 1 : 0;
        }
        band.counts[static_cast<std::size_t>(r)] = n;
    }
}

// A row's ray base in float64, then float: d = ray + (u + 0.5) stepU, the screen point likewise.
struct RowBase {
    float ray[3];
    float screen[3];
};

// Index-space mapping of the crossing of plane m: ix = ax + m bx with
// ax = (S.x + (z0 - S.z) qx) / sx + nx/2 - 0.5, bx = dz qx / sx, q = d.xy / d.z (the same in y),
// S the pixel's screen point. Anchored at S, not at the eye: both S and z0 are near the volume,
// so nothing cancels however far the eye is (distance_mm 1e7 with 5 degrees of parallax puts the
// eye 875 m off axis, where eye.x + zeta q.x would lose the voxel in float).
// Sets up vector k of row r: its lanes' tables and plane ranges, and its own range (vecLo, vecHi).
template <CastMode MODE>
HWY_INLINE void setUpVector(CastContext& c, const RowBase& row, int r, int k) {
    const DF df;
    const DI di;
    const int lanes = CastContext::lanes();
    const CastPlan& p = c.p;
    const CastEye& e = c.e;
    BandState& band = c.band;
    const int u0 = k * lanes;
    const std::size_t at = c.at(r, k);
    const std::size_t vec = static_cast<std::size_t>(r) * c.rowVectors + static_cast<std::size_t>(k);
    if (u0 >= c.rowPixels(r)) {
        band.vecLo[vec] = BIG;  // a packed row's vectors past its pixels: nothing
        band.vecHi[vec] = -BIG;
        return;
    }
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
    const VF big = hn::Set(df, BIG), negBig = hn::Set(df, -BIG);
    const VF pixelStride = hn::Set(df, static_cast<float>(p.pixelStride));
    // Lane l of vector k is pixel u = stride (k lanes + l) of the view, u + 0.5 = l stride + (stride k
    // lanes + 0.5): small integers and halves, exact in float whatever the stride, so a coarse plan's
    // lane has the bits of the full-size plan's lane for the same pixel.
    // A packed lane's pixel is its column times the plan's stride, as an unpacked lane's is: small
    // integers and halves again, exact in float. (No caller casts a packed plan of stride 2 or more
    // today; a hierarchical refinement tried for issue 9 did, and found that columns alone put its
    // rays on the wrong pixels.)
    const VF uc = c.packed ? hn::MulAdd(hn::ConvertTo(df, hn::LoadU(di, &band.columns[at])), pixelStride,
                                        hn::Set(df, 0.5f))
                           : hn::Add(hn::Mul(hn::Iota(df, 0.0f), pixelStride),
                                     hn::Set(df, static_cast<float>(u0 * p.pixelStride) + 0.5f));
    const VF stepUx = hn::Set(df, static_cast<float>(e.stepU[0]));
    const VF stepUy = hn::Set(df, static_cast<float>(e.stepU[1]));
    const VF stepUz = hn::Set(df, static_cast<float>(e.stepU[2]));
    const VF dx = hn::MulAdd(uc, stepUx, hn::Set(df, row.ray[0]));
    const VF dy = hn::MulAdd(uc, stepUy, hn::Set(df, row.ray[1]));
    const VF dzv = hn::MulAdd(uc, stepUz, hn::Set(df, row.ray[2]));
    const VF len2 = hn::MulAdd(dx, dx, hn::MulAdd(dy, dy, hn::Mul(dzv, dzv)));
    // Rays parallel to the planes (|d.z| <= 1e-12 |d|) and lanes past the row's end: none.
    const auto live = hn::And(hn::Gt(hn::Mul(dzv, dzv), hn::Mul(hn::Set(df, 1.0e-24f), len2)),
                              hn::FirstN(df, static_cast<std::size_t>(c.rowPixels(r) - u0)));
    const VF invZ = hn::Div(one, dzv);
    const VF qx = hn::Mul(dx, invZ), qy = hn::Mul(dy, invZ);
    const VF sxv = hn::MulAdd(uc, stepUx, hn::Set(df, row.screen[0]));
    const VF syv = hn::MulAdd(uc, stepUy, hn::Set(df, row.screen[1]));
    const VF toPlane = hn::Sub(hn::Set(df, static_cast<float>(p.planeZ0)),
                               hn::MulAdd(uc, stepUz, hn::Set(df, row.screen[2])));
    const VF ax = hn::MulAdd(hn::MulAdd(toPlane, qx, sxv), hn::Set(df, static_cast<float>(1.0 / p.sx)),
                             hn::Set(df, static_cast<float>(p.nx * 0.5 - 0.5)));
    const VF bx = hn::Mul(hn::Set(df, static_cast<float>(p.dz / p.sx)), qx);
    const VF ay = hn::MulAdd(hn::MulAdd(toPlane, qy, syv), hn::Set(df, static_cast<float>(1.0 / p.sy)),
                             hn::Set(df, static_cast<float>(p.ny * 0.5 - 0.5)));
    const VF by = hn::Mul(hn::Set(df, static_cast<float>(p.dz / p.sy)), qy);
    VF xLo, xHi, yLo, yHi;
    const VF boxLo = hn::Set(df, -0.5f);
    axisRange(ax, bx, boxLo, hn::Set(df, static_cast<float>(p.nx - 0.5)), xLo, xHi);
    axisRange(ay, by, boxLo, hn::Set(df, static_cast<float>(p.ny - 0.5)), yLo, yHi);
    // In front of the eye: t = zeta_m / d.z > 0.
    const auto upZ = hn::Gt(dzv, zero);
    const VF frontLo = hn::Set(df, static_cast<float>(e.frontLo));
    const VF frontHi = hn::Set(df, static_cast<float>(e.frontHi));
    const VF lastM = hn::Set(df, static_cast<float>(p.planeCount - 1));
    VF mLo = hn::Max(hn::Max(xLo, yLo), hn::Max(hn::IfThenElse(upZ, frontLo, negBig), zero));
    VF mHi = hn::Min(hn::Min(xHi, yHi), hn::Min(hn::IfThenElse(upZ, big, frontHi), lastM));
    mLo = hn::IfThenElse(live, hn::Ceil(mLo), big);
    mHi = hn::IfThenElse(live, hn::Floor(mHi), negBig);
    // Lanes without samples still compute addresses (masked out later): zero their tables so
    // that no NaN (0 / 0 of a parallel ray) can reach the float -> int conversion.
    hn::StoreU(hn::IfThenElseZero(live, ax), df, &band.ax[at]);
    hn::StoreU(hn::IfThenElseZero(live, bx), df, &band.bx[at]);
    hn::StoreU(hn::IfThenElseZero(live, ay), df, &band.ay[at]);
    hn::StoreU(hn::IfThenElseZero(live, by), df, &band.by[at]);
    hn::StoreU(mLo, df, &band.mLo[at]);
    hn::StoreU(mHi, df, &band.mHi[at]);
    hn::StoreU(initialAccumulator<MODE>(), df, &band.acc[at]);
    hn::StoreU(zero, df, &band.acc2[at]);
    hn::StoreU(initialWeight<MODE>(), df, &band.weight[at]);
    const float lo = hn::GetLane(hn::MinOfLanes(df, mLo));
    const float hi = hn::GetLane(hn::MaxOfLanes(df, mHi));
    band.vecLo[vec] = lo;
    band.vecHi[vec] = hi;
    if (lo <= hi) {
        c.bandLo = std::min(c.bandLo, lo);
        c.bandHi = std::max(c.bandHi, hi);
    }
}

// Set-up: each pixel's ray tables and plane range, and the band's (bandLo, bandHi).
template <CastMode MODE>
void setUpRays(CastContext& c) {
    const CastEye& e = c.e;
    for (int r = 0; r < c.rows; ++r) {
        const double vc = static_cast<double>(c.v0 + r) * c.p.pixelStride + 0.5;
        RowBase row;
        for (int i = 0; i < 3; ++i) {
            row.ray[i] = static_cast<float>(e.rayOrigin[i] + vc * e.stepV[i]);
            row.screen[i] = static_cast<float>(e.screenOrigin[i] + vc * e.stepV[i]);
        }
        for (int k = 0; k < c.rowVectors; ++k) {
            setUpVector<MODE>(c, row, r, k);
        }
    }
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_RAY_SETUP_INL_H_
