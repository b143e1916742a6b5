// The ray-cast kernel (RayCastKernel.hpp), one vector of pixels at a time, in ray order: a vector of
// adjacent pixels of one row walks the slab's planes front to back with its accumulator, ray tables
// and plane range in registers, as the GL shader does per fragment.
//
// Why this shape (measured; server/render/README.md has the numbers):
// - Planes are axial in volume space, so on plane m the z interpolation is one weight between two
//   slices (no per-sample z index), and the crossing is affine in m: ix = ax + m bx per pixel, one
//   FMA a sample whatever the rotation (the "homography" costs one division a pixel, not a sample).
// - The planes where a ray's crossing lies in the box (and in front of the eye) form one interval of
//   m, worked out per pixel at set-up; a vector walks only the union of its lanes' intervals, so
//   rows and columns outside the volume's projection cost nothing but the set-up.
// - Rows along volume x share their y and z on every plane: a row's plane interpolation is built once
//   with contiguous loads, and its vectors pick their two floats from it by lane permutation from
//   two to four registers of the row where their cells fit there (gathering them where not).
// - Other views go in chunks; where a chunk's footprint on a plane is compact, the plane's z
//   interpolation over it goes into a float scratch first and each sample gathers two 64-bit x-pairs
//   from it. A grazing footprint (unbounded as rays turn parallel to the planes) reads x-neighbours
//   as one 32-bit gather of two int16 voxels (i0 and i0 + 1, little-endian) straight from the
//   volume: four gathers a sample and no copy.
//
// The parts, each a Highway -inl.h compiled once per target through this file (kernel/):
// CastRows (one call: set-up, a path, the results), CastContext (the call's state and the band's
// tables), RaySetup, RowPath, ChunkPath with ChunkFootprint and VolumeSample (its scratch and its
// grazing read), WindowCull (both paths' culling) and Accumulate (what each mode does with a
// sample). This file keeps the dispatch: the per-target loop and the exported entry points.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "render/cpu/RayCastKernel.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <cstdint>
#include <string>
#include <type_traits>

#include "render/cpu/RayCastKernel.hpp"
#include "render/cpu/kernel/CastRows-inl.h"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {

// f(std::integral_constant<CastMode, M>) for the plan's mode M: one switch for both entry points.
template <class F>
HWY_INLINE void forMode(CastMode mode, const F& f) {
    switch (mode) {
        case CastMode::MaxHu:
            return f(std::integral_constant<CastMode, CastMode::MaxHu>{});
        case CastMode::MinHu:
            return f(std::integral_constant<CastMode, CastMode::MinHu>{});
        case CastMode::MeanHu:
            return f(std::integral_constant<CastMode, CastMode::MeanHu>{});
        case CastMode::WeightedMeanHu:
            return f(std::integral_constant<CastMode, CastMode::WeightedMeanHu>{});
        case CastMode::WeightedMaxDisplay:
            return f(std::integral_constant<CastMode, CastMode::WeightedMaxDisplay>{});
        case CastMode::KnotMaxHu:
            return f(std::integral_constant<CastMode, CastMode::KnotMaxHu>{});
        case CastMode::KnotMinHu:
            return f(std::integral_constant<CastMode, CastMode::KnotMinHu>{});
        case CastMode::KnotMeanHu:
            return f(std::integral_constant<CastMode, CastMode::KnotMeanHu>{});
    }
}

void CastRowsImpl(const CastPlan& p, int eye, int v0, int v1, float* out, const std::uint8_t* mask) {
    forMode(p.mode,
            [&](auto mode) HWY_ATTR { castRowsMode<decltype(mode)::value>(p, eye, v0, v1, out, mask); });
}

void CastBothEyesImpl(const CastPlan& p, int v0, int v1, float* left, float* right) {
    forMode(p.mode,
            [&](auto mode) HWY_ATTR { castBothEyesMode<decltype(mode)::value>(p, v0, v1, left, right); });
}

int64_t TargetImpl() {
    return HWY_TARGET;
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace slabcast::render::cpu {

HWY_EXPORT(CastRowsImpl);
HWY_EXPORT(TargetImpl);
HWY_EXPORT(CastBothEyesImpl);

void castRows(const CastPlan& plan, int eye, int v0, int v1, float* out, const std::uint8_t* castMask) {
    HWY_DYNAMIC_DISPATCH(CastRowsImpl)(plan, eye, v0, v1, out, castMask);
}

void castRowsOfBothEyes(const CastPlan& plan, int v0, int v1, float* left, float* right) {
    HWY_DYNAMIC_DISPATCH(CastBothEyesImpl)(plan, v0, v1, left, right);
}

std::string kernelTarget() {
    return hwy::TargetName(HWY_DYNAMIC_DISPATCH(TargetImpl)());
}

bool forceKernelTarget(const std::string& name) {
    int64_t target = 0;
    if (name == "best") {
        hwy::SetSupportedTargetsForTest(0);  // 0: the CPU's own list again
        return true;
    }
#if HWY_ARCH_X86
    if (name == "avx3") {
        target = HWY_AVX3;
    } else if (name == "avx2") {
        target = HWY_AVX2;
    } else if (name == "sse4") {
        target = HWY_SSE4;
    }
#endif
    if (name == "scalar") {
        target = (HWY_TARGETS & HWY_EMU128) != 0 ? HWY_EMU128 : HWY_SCALAR;
    }
    hwy::SetSupportedTargetsForTest(0);
    if (target == 0 || (hwy::SupportedTargets() & target) == 0 || (HWY_TARGETS & target) == 0) {
        return false;
    }
    hwy::SetSupportedTargetsForTest(target);
    return true;
}

}  // namespace slabcast::render::cpu
#endif
