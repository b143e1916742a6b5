#pragma once
// What the CPU renderer's kernel needs for one render, worked out once per render in float64 by
// CpuRenderer from proto::StereoGeometry (proto/GEOMETRY.md) and handed to castRows
// (RayCastKernel.hpp). Plain data: the kernel reads it from every thread and nothing writes it.
//
// Index space: the continuous voxel index of a point, ix = x / sx + nx/2 - 0.5 (and so for y).
// Plane m (0 .. planeCount - 1) is the slab's plane firstInside + m (GEOMETRY.md, "Slab planes"),
// which is axial in volume space; on it the z interpolation is one weight between two slices.

#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>

#include "render/cpu/TileExtremes.hpp"

namespace slabcast::render::cpu {

enum class CastMode {
    MaxHu,               // mip without falloff: max HU, or PROJECTION_NO_SAMPLE
    MinHu,               // minip: min HU, or PROJECTION_NO_SAMPLE
    MeanHu,              // mean without falloff
    WeightedMeanHu,      // mean with falloff: weights relative to each ray's first valid plane
    WeightedMaxDisplay,  // mip with falloff: max w_n g(v_n), the display value in [0, 1]
    // A slice-knot plan (SliceKnots.hpp): plane m is the slab's m-th slice, sampled once, and the
    // slab's planes between two slices are reconstructed from the two samples.
    KnotMaxHu,   // mip: max over each gap of its outermost planes' z interpolation (knotLo, knotHi)
    KnotMinHu,   // minip: the same with min
    KnotMeanHu,  // mean, with or without falloff: sum of knotWeight v / sum of knotWeight
};

// One eye. Pixel (u, v)'s ray direction is d = rayOrigin + (u + 0.5) stepU + (v + 0.5) stepV (mm,
// volume space, from the eye); it crosses plane m (z_m = planeZ0 + m dz) at
// S + (z_m - S.z) / d.z * d, S being the pixel's screen point (the same point as the eye + t d form,
// anchored near the slab so that a far eye loses nothing in float).
struct CastEye {
    double eyeMm[3] = {0, 0, 0};
    double rayOrigin[3] = {0, 0, 0};
    double screenOrigin[3] = {0, 0, 0};  // S(u, v) = screenOrigin + (u + 0.5) stepU + (v + 0.5) stepV
    double stepU[3] = {0, 0, 0};
    double stepV[3] = {0, 0, 0};
    double zeta0 = 0;    // plane 0's z minus the eye's z (mm)
    double frontLo = 0;  // the first m in front of an eye whose rays run up z (d.z > 0)
    double frontHi = 0;  // the last m in front of an eye whose rays run down z (d.z < 0)
};

// Pixel (x, y)'s ray direction d (mm, volume space, from the eye), in float64: the formula above,
// x and y pixels of the view (a coarse plan's pixel times its stride).
inline void pixelRay(const CastEye& e, double x, double y, double d[3]) {
    for (int a = 0; a < 3; ++a) {
        d[a] = e.rayOrigin[a] + (x + 0.5) * e.stepU[a] + (y + 0.5) * e.stepV[a];
    }
}

// The sign of d.z: +1 or -1, or 0 where d is within `share` of |d| of parallel to the planes.
inline int zDirection(const double d[3], double share) {
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    return d[2] > share * len ? 1 : d[2] < -share * len ? -1 : 0;
}

struct CastPlan {
    const int16_t* voxels = nullptr;  // nx * ny * nz, i fastest; nx >= 2 (see CpuRenderer)
    int nx = 0, ny = 0, nz = 0;
    double sx = 1, sy = 1;  // voxel spacing in x and y (mm)
    int width = 0, height = 0;
    // The plan's pixel (u, v) is the view's pixel (pixelStride u, pixelStride v): a refined render's
    // coarse grid (CpuRenderer). The kernel works out that pixel's ray with the very float arithmetic
    // a plan of stride 1 uses for it, so a coarse sample equals the full-size cast's pixel bit for bit
    // (width and height are then the coarse grid's). 1: every pixel.
    int pixelStride = 1;
    // Both eyes' pixel rows run along volume x (stepU has no y or z), so a row's rays share their y
    // and z on every plane: true without rotation or with rotation about x only.
    bool rowsAlongX = false;
    // The general path may interpolate a chunk's footprint on a plane into a scratch first (false:
    // always read the volume directly; SLABCAST_CPU_SCRATCH=0, for measurements).
    bool footprintScratch = true;
    CastMode mode = CastMode::MaxHu;
    int planeCount = 0;  // > 0
    double planeZ0 = 0;  // z of plane 0 (mm, volume space)
    double dz = 0;       // plane step (mm), > 0
    // Per plane: the element offsets of its two slices and the weight of the second.
    std::vector<std::int64_t> slice0, slice1;
    std::vector<float> sliceWeight;
    std::vector<float> mipWeight;   // WeightedMaxDisplay: w_n = exp(-b t / N (n + 0.5))
    float decay = 1;                // WeightedMeanHu: exp(-b t / N), the weight ratio of consecutive planes
    float level = 0, invWidth = 1;  // WeightedMaxDisplay's window
    // Knot modes, per plane (a slice) m: whether some slab plane lies on it (knotSelf), whether some
    // lies in the gap between slices m - 1 and m (knotGap, never for m = 0) and the least and
    // greatest z weight of those (knotLo, knotHi: of slice m over slice m - 1); KnotMeanHu: the
    // slice's share of the slab planes' weights (knotWeight).
    std::vector<std::uint8_t> knotSelf, knotGap;
    std::vector<float> knotLo, knotHi, knotWeight;
    // Window culling (RenderOptions::windowCulled for MaxHu and MinHu; always for WeightedMaxDisplay,
    // whose display values are never cached: there a sample adds at most the pass's greatest weight
    // times g of the bound, against each lane's maximum): a vector skips the planes
    // of a pass when the window cannot show what they would add, bounded by the tiles' extremes
    // over the box its lanes' samples fall in. Mip: every sample at or below cullFloor (display 0,
    // as is no sample), at or below every lane's maximum so far, or every lane's maximum at or above
    // cullTop (full scale). Minip: the mirror image, a skipped lane still without a sample taking
    // cullTop. Exact in display counts for this window; the HU it leaves are not a projection for
    // any other window, so a culled cast is never cached. cullTiles null: no culling.
    const TileExtremes* cullTiles = nullptr;
    float cullFloor = 0, cullTop = 0;                   // HU: display 0 at or below, full scale at or above
    std::vector<int> sliceIndex0, sliceIndex1;          // per plane, slice0 and slice1 as slice numbers
    std::atomic<std::int64_t>* culledPasses = nullptr;  // when set, counts the (vector, pass) skips
    std::atomic<std::int64_t>* testedPasses = nullptr;  // when set, counts the (vector, pass) decided on
    // The brick skip (RenderOptions::brickSkip; MaxHu and MinHu): every vector tests its lanes'
    // running maximum (minimum) against the tiles' bound, even where no tile lies wholly outside the
    // window (where culling alone tests saturation only, which is cheaper). With cullFloor -inf and
    // cullTop +inf (no window culling) it skips only planes whose every sample is at most each
    // lane's maximum so far (mip; at least its minimum for minip), which leaves each lane's result
    // as it was, bit for bit, for any window: a lane with no sample yet (PROJECTION_NO_SAMPLE, or BIG
    // for minip) is below (above) every bound, so it never skips, and a skipped minip lane keeps its
    // minimum (min(acc, +inf) is acc).
    bool brickSkip = false;
    CastEye eyes[2];
};

}  // namespace slabcast::render::cpu
