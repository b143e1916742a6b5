// What each CastMode does with a sample, for both paths (RowPath-inl.h, ChunkPath-inl.h): the
// accumulators' starting values, adding plane m's sample, keeping them between passes, and turning
// them into the pixels' results. Per Highway target (see CastContext-inl.h).

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "render/WindowMap.hpp"
#include "render/cpu/CastPlan.hpp"

#if defined(SLABCAST_RENDER_CPU_KERNEL_ACCUMULATE_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SLABCAST_RENDER_CPU_KERNEL_ACCUMULATE_INL_H_
#undef SLABCAST_RENDER_CPU_KERNEL_ACCUMULATE_INL_H_
#else
#define SLABCAST_RENDER_CPU_KERNEL_ACCUMULATE_INL_H_
#endif

#include <hwy/highway.h>

#include "render/cpu/kernel/CastContext-inl.h"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {

// Knot min/max keep the previous knot's sample in acc2 and whether it had one in weight.
template <CastMode MODE>
constexpr bool KNOT_EXTREME = MODE == CastMode::KnotMaxHu || MODE == CastMode::KnotMinHu;

// The accumulator's value before any sample.
template <CastMode MODE>
HWY_INLINE VF initialAccumulator() {
    const DF df;
    if constexpr (MODE == CastMode::MaxHu || MODE == CastMode::KnotMaxHu) {
        return hn::Set(df, PROJECTION_NO_SAMPLE);
    } else if constexpr (MODE == CastMode::MinHu || MODE == CastMode::KnotMinHu) {
        return hn::Set(df, BIG);
    } else {
        return hn::Zero(df);
    }
}

template <CastMode MODE>
HWY_INLINE VF initialWeight() {
    const DF df;
    return KNOT_EXTREME<MODE> ? hn::Zero(df) : hn::Set(df, 1.0f);
}

// A vector's accumulators between passes (only the mode's own are stored).
HWY_INLINE void loadAccumulators(const BandState& band, std::size_t at, VF& acc, VF& acc2, VF& weight) {
    const DF df;
    acc = hn::LoadU(df, &band.acc[at]);
    acc2 = hn::LoadU(df, &band.acc2[at]);
    weight = hn::LoadU(df, &band.weight[at]);
}

template <CastMode MODE>
HWY_INLINE void storeAccumulators(BandState& band, std::size_t at, VF acc, VF acc2, VF weight) {
    const DF df;
    hn::StoreU(acc, df, &band.acc[at]);
    if constexpr (MODE == CastMode::MeanHu || MODE == CastMode::WeightedMeanHu ||
                  MODE == CastMode::KnotMeanHu || KNOT_EXTREME<MODE>) {
        hn::StoreU(acc2, df, &band.acc2[at]);
    }
    if constexpr (MODE == CastMode::WeightedMeanHu || KNOT_EXTREME<MODE>) {
        hn::StoreU(weight, df, &band.weight[at]);
    }
}

// Knot min/max (KnotMaxHu, KnotMinHu): acc2 holds the previous knot's sample, weight 1 where it had
// one. A gap with a sample at one end only (the ray enters or leaves the box in it) takes that
// sample for both ends.
template <CastMode MODE, class M>
HWY_INLINE void accumulateKnotExtreme(const CastPlan& p, VF value, M valid, int m, VF& acc, VF& acc2,
                                      VF& weight) {
    const DF df;
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
    const auto at = static_cast<std::size_t>(m);
    const auto hadPrevious = hn::Gt(weight, zero);
    const auto either = hn::Or(valid, hadPrevious);
    const VF a = hn::IfThenElse(hadPrevious, acc2, value);
    const VF b = hn::IfThenElse(valid, value, acc2);
    const auto pick = [&](VF x, VF y) HWY_ATTR {
        if constexpr (MODE == CastMode::KnotMaxHu) {
            return hn::Max(x, y);
        } else {
            return hn::Min(x, y);
        }
    };
    const VF none = hn::Set(df, MODE == CastMode::KnotMaxHu ? PROJECTION_NO_SAMPLE : BIG);
    if (p.knotGap[at] != 0) {
        const VF atLo = hn::MulAdd(hn::Set(df, p.knotLo[at]), hn::Sub(b, a), a);
        const VF atHi = hn::MulAdd(hn::Set(df, p.knotHi[at]), hn::Sub(b, a), a);
        acc = pick(acc, hn::IfThenElse(either, pick(atLo, atHi), none));
    }
    if (p.knotSelf[at] != 0) {
        acc = pick(acc, hn::IfThenElse(valid, value, none));
    }
    acc2 = hn::IfThenElse(valid, value, acc2);
    weight = hn::IfThenElse(valid, one, zero);
}

// Adds plane m's sample (value where valid) to a vector's accumulators.
template <CastMode MODE, class M>
HWY_INLINE void accumulate(const CastPlan& p, VF value, M valid, int m, VF& acc, VF& acc2, VF& weight) {
    const DF df;
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
    if constexpr (MODE == CastMode::MaxHu) {
        acc = hn::Max(acc, hn::IfThenElse(valid, value, hn::Set(df, PROJECTION_NO_SAMPLE)));
    } else if constexpr (MODE == CastMode::MinHu) {
        acc = hn::Min(acc, hn::IfThenElse(valid, value, hn::Set(df, BIG)));
    } else if constexpr (MODE == CastMode::MeanHu) {
        acc = hn::Add(acc, hn::IfThenElseZero(valid, value));
        acc2 = hn::Add(acc2, hn::IfThenElseZero(valid, one));
    } else if constexpr (MODE == CastMode::WeightedMeanHu) {
        // weight = decay^(m - first valid m): 1 until the first valid plane, then decaying (valid
        // planes are consecutive); flushed to 0 before it goes subnormal.
        acc = hn::Add(acc, hn::IfThenElseZero(valid, hn::Mul(weight, value)));
        acc2 = hn::Add(acc2, hn::IfThenElseZero(valid, weight));
        weight = hn::IfThenElse(valid, hn::Mul(weight, hn::Set(df, p.decay)), weight);
        weight = hn::IfThenElseZero(hn::Ge(weight, hn::Set(df, 1.0e-30f)), weight);
    } else if constexpr (MODE == CastMode::KnotMeanHu) {
        const VF c = hn::Set(df, p.knotWeight[static_cast<std::size_t>(m)]);
        acc = hn::MulAdd(c, hn::IfThenElseZero(valid, value), acc);
        acc2 = hn::Add(acc2, hn::IfThenElseZero(valid, c));
    } else if constexpr (KNOT_EXTREME<MODE>) {
        accumulateKnotExtreme<MODE>(p, value, valid, m, acc, acc2, weight);
    } else {
        const VF g = hn::Min(hn::Max(hn::MulAdd(hn::Sub(value, hn::Set(df, p.level)), hn::Set(df, p.invWidth),
                                                hn::Set(df, 0.5f)),
                                     zero),
                             one);
        const VF w = hn::Set(df, p.mipWeight[static_cast<std::size_t>(m)]);
        acc = hn::Max(acc, hn::IfThenElseZero(valid, hn::Mul(w, g)));
    }
}

// The results: each pixel's accumulators to its float of out (the eye's image, row-major).
template <CastMode MODE>
void writeResults(const CastContext& c, float* HWY_RESTRICT out) {
    const DF df;
    const int lanes = CastContext::lanes();
    const VF zero = hn::Zero(df), noSample = hn::Set(df, PROJECTION_NO_SAMPLE);
    for (int r = 0; r < c.rows; ++r) {
        float* HWY_RESTRICT row = out + static_cast<std::size_t>(c.v0 + r) * c.p.width;
        for (int k = 0; k < c.rowVectors && k * lanes < c.rowPixels(r); ++k) {
            const int u0 = k * lanes;
            const std::size_t at = c.at(r, k);
            const VF acc = hn::LoadU(df, &c.band.acc[at]);
            VF result = acc;
            if constexpr (MODE == CastMode::MinHu || MODE == CastMode::KnotMinHu) {
                result = hn::IfThenElse(hn::Ge(acc, hn::Set(df, 1.0e29f)), noSample, acc);
            } else if constexpr (MODE == CastMode::MeanHu || MODE == CastMode::WeightedMeanHu ||
                                 MODE == CastMode::KnotMeanHu) {
                const VF acc2 = hn::LoadU(df, &c.band.acc2[at]);
                result = hn::IfThenElse(hn::Gt(acc2, zero), hn::Div(acc, acc2), noSample);
            }
            const int count = std::min(lanes, c.rowPixels(r) - u0);
            if (c.packed) {
                // Back to the pixels the lanes were packed from.
                float values[64];
                hn::StoreU(result, df, values);
                const int32_t* cols = &c.band.columns[at];
                for (int l = 0; l < count; ++l) {
                    row[cols[l]] = values[l];
                }
            } else if (count == lanes) {
                hn::StoreU(result, df, row + u0);
            } else {
                hn::BlendedStore(result, hn::FirstN(df, static_cast<std::size_t>(count)), df, row + u0);
            }
        }
    }
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_ACCUMULATE_INL_H_
