// One castRows call for one CastMode (RayCastKernel.cpp dispatches to it): the set-up
// (RaySetup-inl.h), the passes of either path (RowPath-inl.h where rows run along volume x,
// ChunkPath-inl.h otherwise) and the results (Accumulate-inl.h). Per Highway target (see
// CastContext-inl.h).

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "render/cpu/CastPlan.hpp"

#if defined(SLABCAST_RENDER_CPU_KERNEL_CAST_ROWS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SLABCAST_RENDER_CPU_KERNEL_CAST_ROWS_INL_H_
#undef SLABCAST_RENDER_CPU_KERNEL_CAST_ROWS_INL_H_
#else
#define SLABCAST_RENDER_CPU_KERNEL_CAST_ROWS_INL_H_
#endif

#include <hwy/highway.h>

#include "render/cpu/kernel/Accumulate-inl.h"
#include "render/cpu/kernel/CastContext-inl.h"
#include "render/cpu/kernel/ChunkPath-inl.h"
#include "render/cpu/kernel/RaySetup-inl.h"
#include "render/cpu/kernel/RowPath-inl.h"
#include "render/cpu/kernel/WindowCull-inl.h"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {

// One eye's band of rows [v0, v1): its context over the thread's band state, rays set up.
template <CastMode MODE>
void setUpBand(CastContext& c, int v0, int v1, const std::uint8_t* castMask) {
    const int lanes = CastContext::lanes();
    c.v0 = v0;
    c.rows = v1 - v0;
    c.rowVectors = (c.p.width + lanes - 1) / lanes;
    c.stride = static_cast<std::size_t>(c.rowVectors) * lanes;
    c.packed = castMask != nullptr;
    c.culling = CULLABLE<MODE> && c.p.cullTiles != nullptr;
    c.planesOnOneSide = c.e.frontLo <= 0 || c.e.frontHi >= c.p.planeCount - 1;
    c.band.resize(c.stride * c.rows, static_cast<std::size_t>(c.rowVectors) * c.rows);
    if (c.packed) {
        packCastMask(c, castMask);
    }
    setUpRays<MODE>(c);
}

// The eye's counts into the plan's, and its results into out.
template <CastMode MODE>
void finishBand(CastContext& c, float* HWY_RESTRICT out) {
    if (c.culled > 0 && c.p.culledPasses != nullptr) {
        c.p.culledPasses->fetch_add(c.culled, std::memory_order_relaxed);
    }
    if (c.tested > 0 && c.p.testedPasses != nullptr) {
        c.p.testedPasses->fetch_add(c.tested, std::memory_order_relaxed);
    }
    writeResults<MODE>(c, out);
}

// castRows (RayCastKernel.hpp) for plan mode MODE.
template <CastMode MODE>
void castRowsMode(const CastPlan& p, int eyeIndex, int v0, int v1, float* HWY_RESTRICT out,
                  const std::uint8_t* castMask) {
    thread_local BandState band;
    CastContext c{p, p.eyes[eyeIndex], band};
    setUpBand<MODE>(c, v0, v1, castMask);
    if (c.bandLo <= c.bandHi && p.rowsAlongX) {
        castRowsAlongX<MODE>(c);
    } else if (c.bandLo <= c.bandHi) {
        CastContext* const contexts[1] = {&c};
        castChunks<MODE>(contexts, 1);
    }
    finishBand<MODE>(c, out);
}

// castRowsOfBothEyes (RayCastKernel.hpp) for plan mode MODE: the chunk path walks both eyes' bands
// together, so that they share their scratches.
template <CastMode MODE>
void castBothEyesMode(const CastPlan& p, int v0, int v1, float* HWY_RESTRICT left,
                      float* HWY_RESTRICT right) {
    thread_local BandState bands[2];
    CastContext l{p, p.eyes[0], bands[0]}, r{p, p.eyes[1], bands[1]};
    setUpBand<MODE>(l, v0, v1, nullptr);
    setUpBand<MODE>(r, v0, v1, nullptr);
    if (p.rowsAlongX) {
        for (CastContext* c : {&l, &r}) {
            if (c->bandLo <= c->bandHi) {
                castRowsAlongX<MODE>(*c);
            }
        }
    } else {
        CastContext* const contexts[2] = {&l, &r};
        castChunks<MODE>(contexts, 2);
    }
    finishBand<MODE>(l, left);
    finishBand<MODE>(r, right);
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_CAST_ROWS_INL_H_
