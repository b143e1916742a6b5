#pragma once
// The CPU renderer's inner loop: casts the rays of rows [v0, v1) of one eye through every plane of a
// CastPlan and writes one float a pixel (HU, or the display value for CastMode::WeightedMaxDisplay).
// Written with Google Highway and compiled for every x86 target it knows (SSE4, AVX2, AVX-512, plus
// a portable baseline); the best target the CPU supports is chosen at run time.
// Thread-safe: any number of threads may cast disjoint rows of the same plan at once.

#include <cstdint>
#include <string>

#include "render/cpu/CastPlan.hpp"

namespace slabcast::render::cpu {

// out: the eye's width x height image, row-major; only rows [v0, v1) are written.
// castMask (optional): the eye's width x height flags, row-major; only pixels whose flag is not 0
// are cast and written (the others of out are left as they are), each row's packed into as few
// vectors as they fill.
void castRows(const CastPlan& plan, int eye, int v0, int v1, float* out,
              const std::uint8_t* castMask = nullptr);

// castRows of rows [v0, v1) of both eyes, in one call: the same images as two calls, but a rotated
// view's chunks of the two eyes share the plane interpolations they read (ChunkPath-inl.h), so it
// costs less. left, right: each eye's width x height image.
void castRowsOfBothEyes(const CastPlan& plan, int v0, int v1, float* left, float* right);

// The SIMD target castRows runs on, e.g. "AVX3" (AVX-512) or "AVX2".
std::string kernelTarget();

// Restricts the kernel to one target for measurements: "avx3", "avx2", "sse4", "scalar" (Highway's
// portable baseline), or "best". Process-wide; false for a name that this CPU or build lacks.
bool forceKernelTarget(const std::string& name);

}  // namespace slabcast::render::cpu
