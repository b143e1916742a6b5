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

// castRows (RayCastKernel.hpp) for plan mode MODE.
template <CastMode MODE>
void castRowsMode(const CastPlan& p, int eyeIndex, int v0, int v1, float* HWY_RESTRICT out,
                  const std::uint8_t* castMask) {
    const int lanes = CastContext::lanes();
    thread_local BandState band;
    CastContext c{p, p.eyes[eyeIndex], band};
    c.v0 = v0;
    c.rows = v1 - v0;
    c.rowVectors = (p.width + lanes - 1) / lanes;
    c.stride = static_cast<std::size_t>(c.rowVectors) * lanes;
    c.packed = castMask != nullptr;
    c.culling = CULLABLE<MODE> && p.cullTiles != nullptr;
    c.planesOnOneSide = c.e.frontLo <= 0 || c.e.frontHi >= p.planeCount - 1;
    band.resize(c.stride * c.rows, static_cast<std::size_t>(c.rowVectors) * c.rows);
    if (c.packed) {
        packCastMask(c, castMask);
    }
    setUpRays<MODE>(c);
    if (c.bandLo <= c.bandHi && p.rowsAlongX) {
        castRowsAlongX<MODE>(c);
    } else if (c.bandLo <= c.bandHi) {
        castChunks<MODE>(c);
    }
    if (c.culled > 0 && p.culledPasses != nullptr) {
        p.culledPasses->fetch_add(c.culled, std::memory_order_relaxed);
    }
    if (c.tested > 0 && p.testedPasses != nullptr) {
        p.testedPasses->fetch_add(c.tested, std::memory_order_relaxed);
    }
    writeResults<MODE>(c, out);
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_CAST_ROWS_INL_H_
