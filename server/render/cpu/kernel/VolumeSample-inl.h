// The grazing read (ChunkPath-inl.h): a sample straight from the volume's int16, for footprints too
// wide for a scratch (unbounded as rays turn parallel to the planes), packed chunks and the
// portable scalar target. Per Highway target (see CastContext-inl.h).

#include <cstddef>
#include <cstdint>

#include "render/cpu/CastPlan.hpp"

#if defined(SLABCAST_RENDER_CPU_KERNEL_VOLUME_SAMPLE_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SLABCAST_RENDER_CPU_KERNEL_VOLUME_SAMPLE_INL_H_
#undef SLABCAST_RENDER_CPU_KERNEL_VOLUME_SAMPLE_INL_H_
#else
#define SLABCAST_RENDER_CPU_KERNEL_VOLUME_SAMPLE_INL_H_
#endif

#include <hwy/highway.h>

#include "render/cpu/kernel/CastContext-inl.h"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {

// One sample a lane, trilinear straight from the volume's int16: x-neighbours as one 32-bit pair
// (i0 <= nx - 2 so that the pair exists; at cx = nx - 1, fx = 1), four pairs, two when the plane
// sits on a slice. z first, then x, then y: the order of the scratch (buildScratches, scratchSample),
// so that a sample has the same bits whichever way its chunk reads, and a pixel cast in another
// chunk (a refined render's coarse grid or its sparse cast) equals the full-size cast's.
HWY_INLINE VF volumeSample(const CastPlan& p, int m, VF cx, VF cy, VI nxm2i, VI nym1i, VI nxi) {
    const DF df;
    const DI di;
    const VI i0 = hn::Min(truncateInRange(cx), nxm2i);
    const VF fx = hn::Sub(cx, hn::ConvertTo(df, i0));
    const VI j0 = truncateInRange(cy);
    const VF fy = hn::Sub(cy, hn::ConvertTo(df, j0));
    const VI j1 = hn::Min(hn::Add(j0, hn::Set(di, 1)), nym1i);
    const VI o0 = hn::ShiftLeft<1>(hn::Add(hn::Mul(j0, nxi), i0));
    const VI o1 = hn::ShiftLeft<1>(hn::Add(hn::Mul(j1, nxi), i0));
    const auto first = [&](VI pair) HWY_ATTR {
        return hn::ConvertTo(df, hn::ShiftRight<16>(hn::ShiftLeft<16>(pair)));
    };
    const auto second = [&](VI pair) HWY_ATTR { return hn::ConvertTo(df, hn::ShiftRight<16>(pair)); };
    const int16_t* s0 = p.voxels + p.slice0[static_cast<std::size_t>(m)];
    const float fz = p.sliceWeight[static_cast<std::size_t>(m)];
    const auto rowValue = [&](VI offset) HWY_ATTR {
        const VI pair = hn::GatherOffset(di, reinterpret_cast<const int32_t*>(s0), offset);
        VF a = first(pair), b = second(pair);
        if (fz != 0.0f) {
            const int16_t* s1 = p.voxels + p.slice1[static_cast<std::size_t>(m)];
            const VI upper = hn::GatherOffset(di, reinterpret_cast<const int32_t*>(s1), offset);
            const VF fzv = hn::Set(df, fz);
            a = hn::MulAdd(fzv, hn::Sub(first(upper), a), a);
            b = hn::MulAdd(fzv, hn::Sub(second(upper), b), b);
        }
        return hn::MulAdd(fx, hn::Sub(b, a), a);
    };
    const VF r0 = rowValue(o0), r1 = rowValue(o1);
    return hn::MulAdd(fy, hn::Sub(r1, r0), r0);
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_VOLUME_SAMPLE_INL_H_
