// The kernel's set-up (castRowsMode, CastRows-inl.h): a cast mask's rows packed into their first
// lanes, then each pixel's ray tables, plane range and starting accumulators in the BandState, and
// each vector's union of its lanes' plane ranges. Per Highway target (see CastContext-inl.h).

#include <algorithm>
#include <cmath>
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

// The set-up's floats: the plan's and the eye's constants, worked out once a call, and one row's
// ray base (in float64, then float: d = ray + (u + 0.5) stepU, the screen point likewise).
struct RayConstants {
    float invSx, invSy, centreX, centreY, z0, dzx, dzy, boxHiX, boxHiY, frontLo, frontHi, lastM;
    float stepU[3];
    float pixelStride;
    float ray[3], screen[3];  // the row's
};

inline RayConstants rayConstants(const CastPlan& p, const CastEye& e) {
    RayConstants k{};
    k.invSx = static_cast<float>(1.0 / p.sx);
    k.invSy = static_cast<float>(1.0 / p.sy);
    k.centreX = static_cast<float>(p.nx * 0.5 - 0.5);
    k.centreY = static_cast<float>(p.ny * 0.5 - 0.5);
    k.z0 = static_cast<float>(p.planeZ0);
    k.dzx = static_cast<float>(p.dz / p.sx);
    k.dzy = static_cast<float>(p.dz / p.sy);
    k.boxHiX = static_cast<float>(p.nx - 0.5);
    k.boxHiY = static_cast<float>(p.ny - 0.5);
    k.frontLo = static_cast<float>(e.frontLo);
    k.frontHi = static_cast<float>(e.frontHi);
    k.lastM = static_cast<float>(p.planeCount - 1);
    for (int i = 0; i < 3; ++i) {
        k.stepU[i] = static_cast<float>(e.stepU[i]);
    }
    k.pixelStride = static_cast<float>(p.pixelStride);
    return k;
}

// Vector k's plane interval per lane from its tables: in the box in x and y, in front of the eye
// (t = zeta_m / d.z > 0), within the slab's planes; [BIG, -BIG] for lanes that are not live.
template <class M>
HWY_INLINE void planeRange(const RayConstants& k, VF ax, VF bx, VF ay, VF by, VF dzv, M live, VF& mLo,
                           VF& mHi) {
    const DF df;
    const VF zero = hn::Zero(df), big = hn::Set(df, BIG), negBig = hn::Set(df, -BIG);
    VF xLo, xHi, yLo, yHi;
    const VF boxLo = hn::Set(df, -0.5f);
    axisRange(ax, bx, boxLo, hn::Set(df, k.boxHiX), xLo, xHi);
    axisRange(ay, by, boxLo, hn::Set(df, k.boxHiY), yLo, yHi);
    const auto upZ = hn::Gt(dzv, zero);
    mLo = hn::Max(hn::Max(xLo, yLo), hn::Max(hn::IfThenElse(upZ, hn::Set(df, k.frontLo), negBig), zero));
    mHi = hn::Min(hn::Min(xHi, yHi),
                  hn::Min(hn::IfThenElse(upZ, big, hn::Set(df, k.frontHi)), hn::Set(df, k.lastM)));
    mLo = hn::IfThenElse(live, hn::Ceil(mLo), big);
    mHi = hn::IfThenElse(live, hn::Floor(mHi), negBig);
}

// Whether the lanes' x crossings, ax + m bx, increase (1) or decrease (-1) from each lane to the next
// on every plane m in [lo, hi], by more than the rounding of the crossings and of this test; 0
// otherwise (dead lanes' zeroed tables included). The gap between neighbours is linear in m, so its
// ends decide. The chunk path then takes a vector's least and greatest cells from its first and
// last lanes (ChunkPath-inl.h), exactly: clamping and truncation keep the order. Once a vector a
// cast, so vectorised: a scalar loop over the lanes cost 0.4 ms of a 4 ms pair.
HWY_INLINE std::int8_t laneOrder(const CastPlan& p, VF ax, VF bx, float lo, float hi) {
#if HWY_TARGET == HWY_SCALAR
    (void)p, (void)ax, (void)bx, (void)lo, (void)hi;
    return 0;
#else
    const DF df;
    const DI di;
    const int lanes = CastContext::lanes();
    if (!(lo <= hi)) {
        return 0;
    }
    // Lane l + 1's tables in lane l (the last lane repeats itself and is left out).
    const auto next =
        hn::IndicesFromVec(df, hn::Min(hn::Add(hn::Iota(di, 0), hn::Set(di, 1)), hn::Set(di, lanes - 1)));
    const VF da = hn::Sub(hn::TableLookupLanes(ax, next), ax),
             db = hn::Sub(hn::TableLookupLanes(bx, next), bx);
    // A plane past each end too: the walks take planes between vecLo and vecHi as integers.
    const VF d0 = hn::MulAdd(hn::Set(df, lo - 1.0f), db, da), d1 = hn::MulAdd(hn::Set(df, hi + 1.0f), db, da);
    // Each crossing, and each float of this test, is within a few ulps (2^-24) of the largest
    // |a| + |m b| of the vector's lanes, even where the crossing itself is small (a steep view's
    // far plane 0 puts |a| in the thousands); so is a crossing of the volume, < nx.
    const float bound =
        hn::GetLane(hn::MaxOfLanes(df, hn::Abs(ax))) +
        (std::max(std::abs(lo), std::abs(hi)) + 1.0f) * hn::GetLane(hn::MaxOfLanes(df, hn::Abs(bx)));
    const float margin = 1.0e-3f + 1.0e-6f * (bound + static_cast<float>(p.nx));
    const auto pairs = hn::FirstN(df, static_cast<std::size_t>(lanes - 1));
    const VF up = hn::Min(d0, d1), down = hn::Max(d0, d1);
    if (hn::AllTrue(df, hn::Or(hn::Not(pairs), hn::Gt(up, hn::Set(df, margin))))) {
        return 1;
    }
    if (hn::AllTrue(df, hn::Or(hn::Not(pairs), hn::Lt(down, hn::Set(df, -margin))))) {
        return -1;
    }
    return 0;
#endif
}

// Index-space mapping of the crossing of plane m: ix = ax + m bx with
// ax = (S.x + (z0 - S.z) qx) / sx + nx/2 - 0.5, bx = dz qx / sx, q = d.xy / d.z (the same in y),
// S the pixel's screen point. Anchored at S, not at the eye: both S and z0 are near the volume,
// so nothing cancels however far the eye is (distance_mm 1e7 with 5 degrees of parallax puts the
// eye 875 m off axis, where eye.x + zeta q.x would lose the voxel in float).
// Sets up vector k of row r: its lanes' tables and plane ranges, and its own range (vecLo, vecHi),
// which widens [bandLo, bandHi]. laneStride: lane l's l pixelStride (an unpacked lane's offset).
template <CastMode MODE>
HWY_INLINE void setUpVector(CastContext& c, const RayConstants& kc, VF laneStride, int r, int k,
                            float& bandLo, float& bandHi) {
    const DF df;
    const DI di;
    const int lanes = CastContext::lanes();
    BandState& band = c.band;
    const int u0 = k * lanes;
    const std::size_t at = c.at(r, k);
    const std::size_t vec = static_cast<std::size_t>(r) * c.rowVectors + static_cast<std::size_t>(k);
    if (u0 >= c.rowPixels(r)) {
        band.vecLo[vec] = BIG;  // a packed row's vectors past its pixels: nothing
        band.vecHi[vec] = -BIG;
        band.vecOrder[vec] = 0;
        return;
    }
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
    const VF pixelStride = hn::Set(df, kc.pixelStride);
    // Lane l of vector k is pixel u = stride (k lanes + l) of the view, u + 0.5 = l stride + (stride k
    // lanes + 0.5): small integers and halves, exact in float whatever the stride, so a coarse plan's
    // lane has the bits of the full-size plan's lane for the same pixel.
    // A packed lane's pixel is its column times the plan's stride, as an unpacked lane's is: small
    // integers and halves again, exact in float. (No caller casts a packed plan of stride 2 or more
    // today; a hierarchical refinement tried for issue 9 did, and found that columns alone put its
    // rays on the wrong pixels.)
    const VF uc =
        c.packed
            ? hn::MulAdd(hn::ConvertTo(df, hn::LoadU(di, &band.columns[at])), pixelStride, hn::Set(df, 0.5f))
            : hn::Add(laneStride, hn::Set(df, static_cast<float>(u0 * c.p.pixelStride) + 0.5f));
    const VF stepUx = hn::Set(df, kc.stepU[0]), stepUy = hn::Set(df, kc.stepU[1]),
             stepUz = hn::Set(df, kc.stepU[2]);
    const VF dx = hn::MulAdd(uc, stepUx, hn::Set(df, kc.ray[0]));
    const VF dy = hn::MulAdd(uc, stepUy, hn::Set(df, kc.ray[1]));
    const VF dzv = hn::MulAdd(uc, stepUz, hn::Set(df, kc.ray[2]));
    const VF len2 = hn::MulAdd(dx, dx, hn::MulAdd(dy, dy, hn::Mul(dzv, dzv)));
    // Rays parallel to the planes (|d.z| <= 1e-12 |d|) and lanes past the row's end: none.
    const auto live = hn::And(hn::Gt(hn::Mul(dzv, dzv), hn::Mul(hn::Set(df, 1.0e-24f), len2)),
                              hn::FirstN(df, static_cast<std::size_t>(c.rowPixels(r) - u0)));
    const VF invZ = hn::Div(one, dzv);
    const VF qx = hn::Mul(dx, invZ), qy = hn::Mul(dy, invZ);
    const VF sxv = hn::MulAdd(uc, stepUx, hn::Set(df, kc.screen[0]));
    const VF syv = hn::MulAdd(uc, stepUy, hn::Set(df, kc.screen[1]));
    const VF toPlane = hn::Sub(hn::Set(df, kc.z0), hn::MulAdd(uc, stepUz, hn::Set(df, kc.screen[2])));
    const VF ax = hn::MulAdd(hn::MulAdd(toPlane, qx, sxv), hn::Set(df, kc.invSx), hn::Set(df, kc.centreX));
    const VF bx = hn::Mul(hn::Set(df, kc.dzx), qx);
    const VF ay = hn::MulAdd(hn::MulAdd(toPlane, qy, syv), hn::Set(df, kc.invSy), hn::Set(df, kc.centreY));
    const VF by = hn::Mul(hn::Set(df, kc.dzy), qy);
    VF mLo, mHi;
    planeRange(kc, ax, bx, ay, by, dzv, live, mLo, mHi);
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
    band.vecOrder[vec] =
        c.p.rowsAlongX ? 0
                       : laneOrder(c.p, hn::IfThenElseZero(live, ax), hn::IfThenElseZero(live, bx), lo, hi);
    if (lo <= hi) {
        bandLo = std::min(bandLo, lo);
        bandHi = std::max(bandHi, hi);
    }
}

// Set-up: each pixel's ray tables and plane range, and the band's (bandLo, bandHi).
template <CastMode MODE>
void setUpRays(CastContext& c) {
    const CastEye& e = c.e;
    RayConstants kc = rayConstants(c.p, e);
    // Once a call: Iota is no single instruction on every target.
    const DF df;
    const VF laneStride = hn::Mul(hn::Iota(df, 0.0f), hn::Set(df, kc.pixelStride));
    float bandLo = BIG, bandHi = -BIG;
    for (int r = 0; r < c.rows; ++r) {
        const double vc = static_cast<double>(c.v0 + r) * c.p.pixelStride + 0.5;
        for (int i = 0; i < 3; ++i) {
            kc.ray[i] = static_cast<float>(e.rayOrigin[i] + vc * e.stepV[i]);
            kc.screen[i] = static_cast<float>(e.screenOrigin[i] + vc * e.stepV[i]);
        }
        for (int k = 0; k < c.rowVectors; ++k) {
            setUpVector<MODE>(c, kc, laneStride, r, k, bandLo, bandHi);
        }
    }
    c.bandLo = bandLo;
    c.bandHi = bandHi;
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_RAY_SETUP_INL_H_
