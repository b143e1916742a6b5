// The ray-cast kernel (RayCastKernel.hpp), one vector of pixels at a time, in ray order: a vector of
// adjacent pixels of one row walks the slab's planes front to back with its accumulator, ray tables
// and plane range in registers, as the GL shader does per fragment.
//
// Why this shape (measured; server/render/cpu/README.md has the numbers):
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
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "render/cpu/RayCastKernel.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "render/WindowMap.hpp"
#include "render/cpu/RayCastKernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

constexpr float BIG = 1.0e30f;

// The m interval where lo <= a + m b <= hi, per lane ([BIG, -BIG] when empty).
template <class D, class V>
HWY_INLINE void axisRange(D d, V a, V b, V lo, V hi, V& mLo, V& mHi) {
    const V inv = hn::Div(hn::Set(d, 1.0f), b);
    const V t1 = hn::Mul(hn::Sub(lo, a), inv);
    const V t2 = hn::Mul(hn::Sub(hi, a), inv);
    const auto flat = hn::Eq(b, hn::Zero(d));
    const auto inside = hn::And(hn::Ge(a, lo), hn::Le(a, hi));
    const V big = hn::Set(d, BIG), negBig = hn::Set(d, -BIG);
    mLo = hn::IfThenElse(flat, hn::IfThenElse(inside, negBig, big), hn::Min(t1, t2));
    mHi = hn::IfThenElse(flat, hn::IfThenElse(inside, big, negBig), hn::Max(t1, t2));
}

// Planes a pass of the band walks before moving to the next vector. In ray order (all planes for a
// vector, then the next vector) an unrotated view reads the same (i, j) of every slice in turn, and
// slices 512 KiB apart all map to the same cache sets: measured 22.6 pairs/s at N = 45 straight
// against 42.6 rotated. Walking the band a few planes at a time keeps each pass's slices few (and
// the accumulators of a band of rows stay in L1/L2 between passes).
constexpr int PLANES_PER_PASS = 6;

// The most registers of a plane row that the row path's vectors pick their neighbours from (a
// refined render's coarse grid of scale 4 spans about 4 vectors of the row; beyond, they gather).
constexpr int WINDOW_REGISTERS = 4;

// How far (HU) a sample may round past the extremes of its voxels: a few float roundings of values
// within int16 (ulp 0.004 at 32768), so that a culled pass is one whose samples are surely bounded.
constexpr float CULL_MARGIN = 0.05f;

// Per-thread state of one band of rows: per pixel the ray tables (ax, bx, ay, by: the crossing of
// plane m is (ax + m bx, ay + m by) in index space), the valid plane range and the accumulators.
struct BandState {
    std::vector<float> ax, bx, ay, by, mLo, mHi, acc, acc2, weight;
    std::vector<float> vecLo, vecHi;  // per vector: the union of its lanes' plane ranges
    // With a cast mask: per row, the columns of its flagged pixels, packed from the row's first lane.
    std::vector<int32_t> columns;
    std::vector<int> counts;
    // The general path's z-interpolated footprints, one for each plane of a pass.
    std::vector<float> scratch[PLANES_PER_PASS];

    void resize(std::size_t pixels, std::size_t vectors) {
        for (auto* v : {&ax, &bx, &ay, &by, &mLo, &mHi, &acc, &acc2, &weight}) {
            v->resize(pixels);
        }
        vecLo.resize(vectors);
        vecHi.resize(vectors);
    }
};

// The general path's chunks (RayCastKernel.cpp's CastRowsMode): columns a chunk, and the largest
// scratch it builds for a plane, in pixels of the chunk (beyond it, a grazing footprint, the samples
// read the volume directly).
constexpr int CHUNK_PIXELS = 64;
constexpr int SCRATCH_AREA = 4;

// The voxel-index box [x0, x1] x [y0, y1] that a chunk's samples on one plane can fall in, clamped to
// the volume; the scratch holds one more column and row (the +1 neighbours).
struct Footprint {
    int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    int width() const { return x1 - x0 + 2; }
    int height() const { return y1 - y0 + 2; }
};

// Whether every ray of rows [va, vb] x columns [ua, ub] runs the same way in z, well away from
// parallel to the planes: then each plane meets the rays in the projective image of the rectangle, a
// convex quadrilateral whose corners are the corner pixels' crossings.
// (Pixels of the plan: the view's pixels times the plan's pixelStride.)
inline bool footprintIsConvex(const CastEye& e, int pixelStride, int va, int vb, int ua, int ub) {
    int sign = 0;
    for (int v : {va, vb}) {
        for (int u : {ua, ub}) {
            double d[3];
            pixelRay(e, static_cast<double>(u) * pixelStride, static_cast<double>(v) * pixelStride, d);
            const int s = zDirection(d, 1e-6);
            if (s == 0 || (sign != 0 && s != sign)) {
                return false;
            }
            sign = s;
        }
    }
    return true;
}

// The footprint of a convex chunk on plane m, from its corner pixels' ray tables (the same float
// arithmetic as the lanes', with a margin for the interior's rounding); false when it misses the box.
template <class Band>
bool chunkFootprint(const CastPlan& p, const Band& band, std::size_t stride, int rows, int ua, int ub, int m,
                    Footprint& fp) {
    constexpr float MARGIN = 0.01f;
    float xMin = BIG, xMax = -BIG, yMin = BIG, yMax = -BIG;
    const float mf = static_cast<float>(m);
    for (int r : {0, rows - 1}) {
        for (int u : {ua, ub}) {
            const std::size_t at = static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(u);
            const float x = std::fma(mf, band.bx[at], band.ax[at]);
            const float y = std::fma(mf, band.by[at], band.ay[at]);
            xMin = std::min(xMin, x), xMax = std::max(xMax, x);
            yMin = std::min(yMin, y), yMax = std::max(yMax, y);
        }
    }
    if (xMax < -0.5f - MARGIN || yMax < -0.5f - MARGIN || xMin > static_cast<float>(p.nx) - 0.5f + MARGIN ||
        yMin > static_cast<float>(p.ny) - 0.5f + MARGIN) {
        return false;
    }
    const auto clampIndex = [](float v, int n) {
        return std::clamp(static_cast<int>(std::floor(std::clamp(v, 0.0f, static_cast<float>(n - 1)))), 0,
                          n - 1);
    };
    fp.x0 = clampIndex(xMin - MARGIN, p.nx);
    fp.x1 = clampIndex(xMax + MARGIN, p.nx);
    fp.y0 = clampIndex(yMin - MARGIN, p.ny);
    fp.y1 = clampIndex(yMax + MARGIN, p.ny);
    return true;
}

// One sample a lane, trilinear straight from the volume's int16: x-neighbours as one 32-bit pair
// (i0 <= nx - 2 so that the pair exists; at cx = nx - 1, fx = 1), four pairs, two when the plane
// sits on a slice. z first, then x, then y: the order of the scratch (buildScratch, scratchSample),
// so that a sample has the same bits whichever way its chunk reads, and a pixel cast in another
// chunk (a refined render's coarse grid or its sparse cast) equals the full-size cast's.
template <class DF, class VF = hn::Vec<DF>, class VI = hn::Vec<hn::RebindToSigned<DF>>>
HWY_INLINE VF volumeSample(DF df, const CastPlan& p, int m, VF cx, VF cy, VI nxm2i, VI nym1i, VI nxi) {
    const hn::RebindToSigned<DF> di;
    const VI i0 = hn::Min(hn::ConvertTo(di, cx), nxm2i);
    const VF fx = hn::Sub(cx, hn::ConvertTo(df, i0));
    const VI j0 = hn::ConvertTo(di, cy);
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

#if HWY_TARGET != HWY_SCALAR
// Plane m's z interpolation over the footprint (and one more column and row, clamped at the
// volume's edge), row-major with the footprint's width.
template <class DF>
void buildScratch(DF df, const CastPlan& p, int m, const Footprint& fp, std::vector<float>& scratch) {
    const hn::RebindToSigned<DF> di;
    const hn::Rebind<int16_t, DF> d16;
    const int lanes = static_cast<int>(hn::Lanes(df));
    const int sw = fp.width(), sh = fp.height();
    scratch.resize(static_cast<std::size_t>(sw) * sh);
    const float fz = p.sliceWeight[static_cast<std::size_t>(m)];
    const auto fzv = hn::Set(df, fz);
    const int16_t* s0 = p.voxels + p.slice0[static_cast<std::size_t>(m)];
    const int16_t* s1 = p.voxels + p.slice1[static_cast<std::size_t>(m)];
    const int inside = std::min(sw, p.nx - fp.x0);  // columns x0 .. x0 + inside - 1 exist
    const auto load = [&](const int16_t* q)
                          HWY_ATTR { return hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(d16, q))); };
    for (int j = 0; j < sh; ++j) {
        const std::size_t row = static_cast<std::size_t>(std::min(fp.y0 + j, p.ny - 1)) * p.nx + fp.x0;
        const int16_t* a = s0 + row;
        const int16_t* b = s1 + row;
        float* out = &scratch[static_cast<std::size_t>(j) * sw];
        int i = 0;
        if (fz != 0.0f) {
            for (; i + lanes <= inside; i += lanes) {
                const auto lo = load(a + i);
                hn::StoreU(hn::MulAdd(fzv, hn::Sub(load(b + i), lo), lo), df, out + i);
            }
            // The tail with the vectors' own MulAdd (one lane): an FMA where the target has one, a
            // multiply and an add where it has not (SSE4), so every column rounds alike.
            const hn::CappedTag<float, 1> d1;
            for (; i < inside; ++i) {
                const auto lo = hn::Set(d1, static_cast<float>(a[i]));
                out[i] = hn::GetLane(
                    hn::MulAdd(hn::Set(d1, fz), hn::Sub(hn::Set(d1, static_cast<float>(b[i])), lo), lo));
            }
        } else {
            for (; i + lanes <= inside; i += lanes) {
                hn::StoreU(load(a + i), df, out + i);
            }
            for (; i < inside; ++i) {
                out[i] = a[i];
            }
        }
        for (; i < sw; ++i) {
            out[i] = out[inside - 1];  // past the volume's last column: its copy
        }
    }
}

// One sample a lane, bilinear in the scratch: the x-pairs (i0, i0 + 1) of rows j0 and j0 + 1 as
// 64-bit gathers, split into their first and second floats. Lanes without a sample are clamped into
// the scratch (their value is masked out later).
template <class DF, class VF = hn::Vec<DF>, class VI = hn::Vec<hn::RebindToSigned<DF>>>
HWY_INLINE VF scratchSample(DF df, const std::vector<float>& scratch, const Footprint& fp, VF cx, VF cy,
                            VI nxm2i) {
    const hn::RebindToSigned<DF> di;
    const hn::Repartition<int64_t, DF> d64;
    const hn::Half<decltype(di)> dh;
    const VI x0 = hn::Set(di, fp.x0), x1 = hn::Set(di, fp.x1), y0 = hn::Set(di, fp.y0),
             y1 = hn::Set(di, fp.y1);
    const VI i0 = hn::Min(hn::Max(hn::Min(hn::ConvertTo(di, cx), nxm2i), x0), x1);
    const VF fx = hn::Sub(cx, hn::ConvertTo(df, i0));
    const VI j0 = hn::Min(hn::Max(hn::ConvertTo(di, cy), y0), y1);
    const VF fy = hn::Sub(cy, hn::ConvertTo(df, j0));
    const VI offset =
        hn::ShiftLeft<2>(hn::Add(hn::Mul(hn::Sub(j0, y0), hn::Set(di, fp.width())), hn::Sub(i0, x0)));
    const auto lo = hn::PromoteTo(d64, hn::LowerHalf(dh, offset));
    const auto hi = hn::PromoteTo(d64, hn::UpperHalf(dh, offset));
    const auto next = hn::Set(d64, static_cast<int64_t>(fp.width()) * 4);
    const int64_t* base = reinterpret_cast<const int64_t*>(scratch.data());
    const auto row = [&](hn::Vec<decltype(d64)> l, hn::Vec<decltype(d64)> h) HWY_ATTR {
        const VF pl = hn::BitCast(df, hn::GatherOffset(d64, base, l));
        const VF ph = hn::BitCast(df, hn::GatherOffset(d64, base, h));
        const VF a = hn::ConcatEven(df, ph, pl), b = hn::ConcatOdd(df, ph, pl);
        return hn::MulAdd(fx, hn::Sub(b, a), a);
    };
    const VF r0 = row(lo, hi);
    const VF r1 = row(hn::Add(lo, next), hn::Add(hi, next));
    return hn::MulAdd(fy, hn::Sub(r1, r0), r0);
}
#endif

template <CastMode MODE>
void CastRowsMode(const CastPlan& p, int eyeIndex, int v0, int v1, float* HWY_RESTRICT out,
                  const std::uint8_t* castMask) {
    const hn::ScalableTag<float> df;
    const hn::RebindToSigned<decltype(df)> di;
    using VF = hn::Vec<decltype(df)>;
    using VI = hn::Vec<decltype(di)>;
    const int lanes = static_cast<int>(hn::Lanes(df));
    const CastEye& e = p.eyes[eyeIndex];
    const int rowVectors = (p.width + lanes - 1) / lanes;
    const int rows = v1 - v0;
    const std::size_t stride = static_cast<std::size_t>(rowVectors) * lanes;
    thread_local BandState band;
    band.resize(stride * rows, static_cast<std::size_t>(rowVectors) * rows);
    // A cast mask packs each row's flagged pixels into its first lanes, so that a sparse cast costs
    // the pixels it casts, not every vector they touch (16 lanes on AVX-512: measured 0.15 of the
    // pixels flagged in 0.39 of the vectors on a 512x512 refined mip). Lane l of packed vector k is
    // then pixel columns[k lanes + l] of the row, with the same ray arithmetic as unpacked.
    const bool packed = castMask != nullptr;
    if (packed) {
        band.columns.resize(stride * rows);
        band.counts.resize(static_cast<std::size_t>(rows));
        for (int r = 0; r < rows; ++r) {
            const std::uint8_t* flags = castMask + static_cast<std::size_t>(v0 + r) * p.width;
            int32_t* cols = &band.columns[static_cast<std::size_t>(r) * stride];
            // A vector of flags at a time: each vector's flagged columns compressed to the front and
            // stored whole (its tail is overwritten next, and n + lanes <= u + lanes <= stride keeps
            // the store in the row). The scalar loop cost 0.07 of a refined N = 9 pair.
            int n = 0, u = 0;
#if HWY_TARGET != HWY_SCALAR
            const hn::Rebind<std::uint8_t, decltype(di)> d8;
            for (; u + lanes <= p.width; u += lanes) {
                const auto flagged = hn::Ne(hn::PromoteTo(di, hn::LoadU(d8, flags + u)), hn::Zero(di));
                hn::StoreU(hn::Compress(hn::Iota(di, u), flagged), di, cols + n);
                n += static_cast<int>(hn::CountTrue(di, flagged));
            }
#endif
            for (; u < p.width; ++u) {
                cols[n] = u;
                n += flags[u] != 0 ? 1 : 0;
            }
            band.counts[static_cast<std::size_t>(r)] = n;
        }
    }
    // Pixels (lanes) in row r: all of them, or its packed ones.
    const auto rowPixels = [&](int r) { return packed ? band.counts[static_cast<std::size_t>(r)] : p.width; };

    // Index-space mapping of the crossing of plane m: ix = ax + m bx with
    // ax = (S.x + (z0 - S.z) qx) / sx + nx/2 - 0.5, bx = dz qx / sx, q = d.xy / d.z (the same in y),
    // S the pixel's screen point. Anchored at S, not at the eye: both S and z0 are near the volume,
    // so nothing cancels however far the eye is (distance_mm 1e7 with 5 degrees of parallax puts the
    // eye 875 m off axis, where eye.x + zeta q.x would lose the voxel in float).
    const VF invSx = hn::Set(df, static_cast<float>(1.0 / p.sx));
    const VF invSy = hn::Set(df, static_cast<float>(1.0 / p.sy));
    const VF centreX = hn::Set(df, static_cast<float>(p.nx * 0.5 - 0.5));
    const VF centreY = hn::Set(df, static_cast<float>(p.ny * 0.5 - 0.5));
    const VF z0 = hn::Set(df, static_cast<float>(p.planeZ0));
    const VF dzx = hn::Set(df, static_cast<float>(p.dz / p.sx));
    const VF dzy = hn::Set(df, static_cast<float>(p.dz / p.sy));
    const VF boxLo = hn::Set(df, -0.5f);
    const VF boxHiX = hn::Set(df, static_cast<float>(p.nx - 0.5));
    const VF boxHiY = hn::Set(df, static_cast<float>(p.ny - 0.5));
    const VF frontLo = hn::Set(df, static_cast<float>(e.frontLo));
    const VF frontHi = hn::Set(df, static_cast<float>(e.frontHi));
    const VF lastM = hn::Set(df, static_cast<float>(p.planeCount - 1));
    const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
    const VF big = hn::Set(df, BIG), negBig = hn::Set(df, -BIG);
    const VF stepUx = hn::Set(df, static_cast<float>(e.stepU[0]));
    const VF stepUy = hn::Set(df, static_cast<float>(e.stepU[1]));
    const VF stepUz = hn::Set(df, static_cast<float>(e.stepU[2]));
    // Lane l of vector k is pixel u = stride (k lanes + l) of the view, u + 0.5 = l stride + (stride k
    // lanes + 0.5): small integers and halves, exact in float whatever the stride, so a coarse plan's
    // lane has the bits of the full-size plan's lane for the same pixel.
    const int pixelStride = p.pixelStride;
    const VF laneStride = hn::Mul(hn::Iota(df, 0.0f), hn::Set(df, static_cast<float>(pixelStride)));
    const VF parallelShare = hn::Set(df, 1.0e-24f);
    const VF noSample = hn::Set(df, PROJECTION_NO_SAMPLE);
    // Knot min/max keep the previous knot's sample in acc2 and whether it had one in weight.
    constexpr bool KNOT_EXTREME = MODE == CastMode::KnotMaxHu || MODE == CastMode::KnotMinHu;
    VF initial = zero;
    if constexpr (MODE == CastMode::MaxHu || MODE == CastMode::KnotMaxHu) {
        initial = noSample;
    } else if constexpr (MODE == CastMode::MinHu || MODE == CastMode::KnotMinHu) {
        initial = big;
    }
    const VF initialWeight = KNOT_EXTREME ? zero : one;

    // Set-up: each pixel's ray tables and plane range.
    float bandLo = BIG, bandHi = -BIG;
    for (int r = 0; r < rows; ++r) {
        // The row's ray base in float64, then float: d = row + (u + 0.5) stepU.
        const double vc = static_cast<double>(v0 + r) * pixelStride + 0.5;
        const VF rowX = hn::Set(df, static_cast<float>(e.rayOrigin[0] + vc * e.stepV[0]));
        const VF rowY = hn::Set(df, static_cast<float>(e.rayOrigin[1] + vc * e.stepV[1]));
        const VF rowZ = hn::Set(df, static_cast<float>(e.rayOrigin[2] + vc * e.stepV[2]));
        const VF screenX = hn::Set(df, static_cast<float>(e.screenOrigin[0] + vc * e.stepV[0]));
        const VF screenY = hn::Set(df, static_cast<float>(e.screenOrigin[1] + vc * e.stepV[1]));
        const VF screenZ = hn::Set(df, static_cast<float>(e.screenOrigin[2] + vc * e.stepV[2]));
        for (int k = 0; k < rowVectors; ++k) {
            const int u0 = k * lanes;
            const std::size_t at = static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(u0);
            const std::size_t vec = static_cast<std::size_t>(r) * rowVectors + static_cast<std::size_t>(k);
            if (u0 >= rowPixels(r)) {
                band.vecLo[vec] = BIG;  // a packed row's vectors past its pixels: nothing
                band.vecHi[vec] = -BIG;
                continue;
            }
            // A packed lane's pixel is its column times the plan's stride, as an unpacked lane's is:
            // small integers and halves again, exact in float. (No caller casts a packed plan of
            // stride 2 or more today; a hierarchical refinement tried for issue 9 did, and found
            // that columns alone put its rays on the wrong pixels.)
            const VF uc = packed
                              ? hn::MulAdd(hn::ConvertTo(df, hn::LoadU(di, &band.columns[at])),
                                           hn::Set(df, static_cast<float>(pixelStride)), hn::Set(df, 0.5f))
                              : hn::Add(laneStride, hn::Set(df, static_cast<float>(u0 * pixelStride) + 0.5f));
            const VF dx = hn::MulAdd(uc, stepUx, rowX);
            const VF dy = hn::MulAdd(uc, stepUy, rowY);
            const VF dzv = hn::MulAdd(uc, stepUz, rowZ);
            const VF len2 = hn::MulAdd(dx, dx, hn::MulAdd(dy, dy, hn::Mul(dzv, dzv)));
            // Rays parallel to the planes (|d.z| <= 1e-12 |d|) and lanes past the row's end: none.
            const auto live = hn::And(hn::Gt(hn::Mul(dzv, dzv), hn::Mul(parallelShare, len2)),
                                      hn::FirstN(df, static_cast<std::size_t>(rowPixels(r) - u0)));
            const VF invZ = hn::Div(one, dzv);
            const VF qx = hn::Mul(dx, invZ), qy = hn::Mul(dy, invZ);
            const VF sxv = hn::MulAdd(uc, stepUx, screenX);
            const VF syv = hn::MulAdd(uc, stepUy, screenY);
            const VF toPlane = hn::Sub(z0, hn::MulAdd(uc, stepUz, screenZ));
            const VF ax = hn::MulAdd(hn::MulAdd(toPlane, qx, sxv), invSx, centreX), bx = hn::Mul(dzx, qx);
            const VF ay = hn::MulAdd(hn::MulAdd(toPlane, qy, syv), invSy, centreY), by = hn::Mul(dzy, qy);
            VF xLo, xHi, yLo, yHi;
            axisRange(df, ax, bx, boxLo, boxHiX, xLo, xHi);
            axisRange(df, ay, by, boxLo, boxHiY, yLo, yHi);
            // In front of the eye: t = zeta_m / d.z > 0.
            const auto upZ = hn::Gt(dzv, zero);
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
            hn::StoreU(initial, df, &band.acc[at]);
            hn::StoreU(zero, df, &band.acc2[at]);
            hn::StoreU(initialWeight, df, &band.weight[at]);
            const float lo = hn::GetLane(hn::MinOfLanes(df, mLo));
            const float hi = hn::GetLane(hn::MaxOfLanes(df, mHi));
            band.vecLo[vec] = lo;
            band.vecHi[vec] = hi;
            if (lo <= hi) {
                bandLo = std::min(bandLo, lo);
                bandHi = std::max(bandHi, hi);
            }
        }
    }

    // The passes: each vector walks PLANES_PER_PASS planes (of those its lanes can see) at a time.
    const VF nxm1 = hn::Set(df, static_cast<float>(p.nx - 1));
    const VF nym1 = hn::Set(df, static_cast<float>(p.ny - 1));
    const VI nxm2i = hn::Set(di, std::max(p.nx - 2, 0));
    const VI nym1i = hn::Set(di, p.ny - 1);
    const VI nxi = hn::Set(di, p.nx);
    const VI onei = hn::Set(di, 1);
    const VF decay = hn::Set(df, p.decay);
    const VF tiny = hn::Set(df, 1.0e-30f);
    const VF level = hn::Set(df, p.level), invWidth = hn::Set(df, p.invWidth), half = hn::Set(df, 0.5f);
    // The planes within [first, last] that some vector of rows [r0, r1) x vectors [k0, k1) of the band
    // can see (its lanes' plane ranges), as [mFirst, mLast]; false when there are none.
    const auto visiblePlanes = [&](int r0, int r1, int k0, int k1, int first, int last, int& mFirst,
                                   int& mLast) {
        float lo = BIG, hi = -BIG;
        for (int r = r0; r < r1; ++r) {
            for (int k = k0; k < k1; ++k) {
                const std::size_t vec =
                    static_cast<std::size_t>(r) * rowVectors + static_cast<std::size_t>(k);
                if (band.vecLo[vec] <= band.vecHi[vec]) {
                    lo = std::min(lo, band.vecLo[vec]);
                    hi = std::max(hi, band.vecHi[vec]);
                }
            }
        }
        mFirst = std::max(first, static_cast<int>(std::min(lo, 1.0e9f)));
        mLast = std::min(last, static_cast<int>(std::max(hi, -1.0f)));
        return mFirst <= mLast;
    };
    // A vector's accumulators between passes (only the mode's own are stored).
    const auto loadAccumulators = [&](std::size_t at, VF& acc, VF& acc2, VF& weight) HWY_ATTR {
        acc = hn::LoadU(df, &band.acc[at]);
        acc2 = hn::LoadU(df, &band.acc2[at]);
        weight = hn::LoadU(df, &band.weight[at]);
    };
    const auto storeAccumulators = [&](std::size_t at, VF acc, VF acc2, VF weight) HWY_ATTR {
        hn::StoreU(acc, df, &band.acc[at]);
        if constexpr (MODE == CastMode::MeanHu || MODE == CastMode::WeightedMeanHu ||
                      MODE == CastMode::KnotMeanHu || KNOT_EXTREME) {
            hn::StoreU(acc2, df, &band.acc2[at]);
        }
        if constexpr (MODE == CastMode::WeightedMeanHu || KNOT_EXTREME) {
            hn::StoreU(weight, df, &band.weight[at]);
        }
    };
    // Adds plane m's sample (value where valid) to a vector's accumulators.
    const auto accumulate = [&](VF value, auto valid, int m, VF& acc, VF& acc2, VF& weight) HWY_ATTR {
        if constexpr (MODE == CastMode::MaxHu) {
            acc = hn::Max(acc, hn::IfThenElse(valid, value, noSample));
        } else if constexpr (MODE == CastMode::MinHu) {
            acc = hn::Min(acc, hn::IfThenElse(valid, value, big));
        } else if constexpr (MODE == CastMode::MeanHu) {
            acc = hn::Add(acc, hn::IfThenElseZero(valid, value));
            acc2 = hn::Add(acc2, hn::IfThenElseZero(valid, one));
        } else if constexpr (MODE == CastMode::WeightedMeanHu) {
            // weight = decay^(m - first valid m): 1 until the first valid plane, then decaying (valid
            // planes are consecutive); flushed to 0 before it goes subnormal.
            acc = hn::Add(acc, hn::IfThenElseZero(valid, hn::Mul(weight, value)));
            acc2 = hn::Add(acc2, hn::IfThenElseZero(valid, weight));
            weight = hn::IfThenElse(valid, hn::Mul(weight, decay), weight);
            weight = hn::IfThenElseZero(hn::Ge(weight, tiny), weight);
        } else if constexpr (MODE == CastMode::KnotMeanHu) {
            const VF c = hn::Set(df, p.knotWeight[static_cast<std::size_t>(m)]);
            acc = hn::MulAdd(c, hn::IfThenElseZero(valid, value), acc);
            acc2 = hn::Add(acc2, hn::IfThenElseZero(valid, c));
        } else if constexpr (KNOT_EXTREME) {
            // acc2: the previous knot's sample, weight: 1 where it had one. A gap with a sample at one
            // end only (the ray enters or leaves the box in it) takes that sample for both ends.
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
            const VF none = MODE == CastMode::KnotMaxHu ? noSample : big;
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
        } else {
            const VF g = hn::Min(hn::Max(hn::MulAdd(hn::Sub(value, level), invWidth, half), zero), one);
            const VF w = hn::Set(df, p.mipWeight[static_cast<std::size_t>(m)]);
            acc = hn::Max(acc, hn::IfThenElseZero(valid, hn::Mul(w, g)));
        }
    };
    // Window culling (CastPlan::cullTiles): a vector skips planes [mBegin, mEnd] of a pass where a
    // bound on every sample it would add there cannot change what its lanes show. Minip lanes that
    // skip to the top without a sample take the top (see CastPlan).
    constexpr bool CULLABLE =
        MODE == CastMode::MaxHu || MODE == CastMode::MinHu || MODE == CastMode::WeightedMaxDisplay;
    // Mip bounds its samples from above (the tiles' greatest voxels), minip from below.
    constexpr bool BOUND_ABOVE = MODE != CastMode::MinHu;
    const bool culling = CULLABLE && p.cullTiles != nullptr;
    std::int64_t culled = 0;
    // The decision given one bound on every sample the vector would add on planes [mBegin, mEnd]:
    // each lane compares it with its own maximum so far (cheaper than cullPass, and tighter).
    const VF floorV = hn::Set(df, p.cullFloor), topV = hn::Set(df, p.cullTop);
    const auto cullBy = [&](VF & acc, VF mLo, VF mHi, float bound, int mBegin, int mEnd) HWY_ATTR
                        __attribute__((always_inline))
                            ->bool {
        if constexpr (!CULLABLE) {
            return false;
        } else {
            const auto active = hn::And(hn::Le(mLo, hn::Set(df, static_cast<float>(mEnd))),
                                        hn::Ge(mHi, hn::Set(df, static_cast<float>(mBegin))));
            const VF b = hn::Set(df, bound);
            if constexpr (MODE == CastMode::WeightedMaxDisplay) {
                // A sample adds w_m g(v) <= (the pass's greatest w) g(bound), in the accumulator's
                // own float arithmetic (each step monotone), so skipping where that is at most a
                // lane's maximum leaves its maximum as it was, bit for bit.
                float w = 0;
                for (int m = mBegin; m <= mEnd; ++m) {
                    w = std::max(w, p.mipWeight[static_cast<std::size_t>(m)]);
                }
                const VF g = hn::Min(hn::Max(hn::MulAdd(hn::Sub(b, level), invWidth, half), zero), one);
                return hn::AllTrue(df, hn::Or(hn::Not(active), hn::Le(hn::Mul(hn::Set(df, w), g), acc)));
            } else if constexpr (MODE == CastMode::MaxHu) {
                const auto may = hn::Or(hn::Le(b, hn::Max(acc, floorV)), hn::Ge(acc, topV));
                return hn::AllTrue(df, hn::Or(hn::Not(active), may));
            } else {
                const auto may = hn::Or(hn::Ge(b, hn::Min(acc, topV)), hn::Le(acc, floorV));
                if (!hn::AllTrue(df, hn::Or(hn::Not(active), may))) {
                    return false;
                }
                acc = hn::Min(acc, hn::IfThenElse(active, topV, big));
                return true;
            }
        }
    };
    // The fallback decision, from the tiles over the box of every active lane's samples (the crossing
    // is affine in m, so the box is the one spanned at mBegin and mEnd; clamped as the samples are),
    // found by reductions over the lanes.
    const auto cullPass = [&](VF & acc, VF mLo, VF mHi, VF ax, VF bx, VF ay, VF by, int mBegin, int mEnd)
                              HWY_ATTR __attribute__((always_inline))
                                  ->bool {
        if constexpr (!CULLABLE) {
            return false;
        } else {
            const VF mA = hn::Set(df, static_cast<float>(mBegin)), mB = hn::Set(df, static_cast<float>(mEnd));
            const auto active = hn::And(hn::Le(mLo, mB), hn::Ge(mHi, mA));
            if (hn::AllFalse(df, active)) {
                return false;
            }
            float accLeast = 0, accMost = 0;
            if constexpr (MODE == CastMode::MaxHu) {
                accLeast = hn::GetLane(hn::MinOfLanes(df, hn::IfThenElse(active, acc, big)));
                if (accLeast >= p.cullTop) {
                    return true;
                }
            } else if constexpr (MODE == CastMode::MinHu) {
                accMost = hn::GetLane(hn::MaxOfLanes(df, hn::IfThenElse(active, acc, negBig)));
                if (accMost <= p.cullFloor) {
                    return true;
                }
            }
            const auto clampX = [&](VF m)
                                    HWY_ATTR { return hn::Min(hn::Max(hn::MulAdd(m, bx, ax), zero), nxm1); };
            const auto clampY = [&](VF m)
                                    HWY_ATTR { return hn::Min(hn::Max(hn::MulAdd(m, by, ay), zero), nym1); };
            const VF xA = clampX(mA), xB = clampX(mB), yA = clampY(mA), yB = clampY(mB);
            const auto lowest = [&](VF a, VF b) HWY_ATTR {
                return static_cast<int>(
                    hn::GetLane(hn::MinOfLanes(df, hn::IfThenElse(active, hn::Min(a, b), big))));
            };
            const auto highest = [&](VF a, VF b) HWY_ATTR {
                return static_cast<int>(
                    hn::GetLane(hn::MaxOfLanes(df, hn::IfThenElse(active, hn::Max(a, b), negBig))));
            };
            const int i0 = lowest(xA, xB), i1 = std::min(highest(xA, xB) + 1, p.nx - 1);
            const int j0 = lowest(yA, yB), j1 = std::min(highest(yA, yB) + 1, p.ny - 1);
            const int k0 = p.sliceIndex0[static_cast<std::size_t>(mBegin)];
            const int k1 = p.sliceIndex1[static_cast<std::size_t>(mEnd)];
            if constexpr (MODE == CastMode::WeightedMaxDisplay) {
                return cullBy(acc, mLo, mHi,
                              static_cast<float>(p.cullTiles->greatest(i0, i1, j0, j1, k0, k1)) + CULL_MARGIN,
                              mBegin, mEnd);
            } else if constexpr (MODE == CastMode::MaxHu) {
                const float bound =
                    static_cast<float>(p.cullTiles->greatest(i0, i1, j0, j1, k0, k1)) + CULL_MARGIN;
                return bound <= std::max(accLeast, p.cullFloor);
            } else {
                const float bound =
                    static_cast<float>(p.cullTiles->least(i0, i1, j0, j1, k0, k1)) - CULL_MARGIN;
                if (bound < std::min(accMost, p.cullTop)) {
                    return false;
                }
                acc = hn::Min(acc, hn::IfThenElse(active, hn::Set(df, p.cullTop), big));
                return true;
            }
        }
    };
    // The voxel box [i0, i1] x [j0, j1] holding every sample of the vector at `at` on planes [mBegin,
    // mEnd], from its first and last lanes' crossings alone: a row's pixels lie on a line, whose rays
    // cross a plane on a line in the same order, so the lanes between lie between (clamped as the
    // samples are, and a voxel wider each way for rounding). That holds where the end lanes' rays
    // meet the box in front of the eye and every plane lies on one side of it (so that no ray's
    // crossing is behind); false otherwise (then cullPass's reductions decide).
    const bool planesOnOneSide = e.frontLo <= 0 || e.frontHi >= p.planeCount - 1;
    const auto hullBox = [&](std::size_t at, int liveLanes, int mBegin, int mEnd, int& i0, int& i1, int& j0,
                             int& j1) __attribute__((always_inline)) {
        const std::size_t last = at + static_cast<std::size_t>(liveLanes - 1);
        if (!planesOnOneSide || liveLanes < 1 || !(band.mLo[at] <= band.mHi[at]) ||
            !(band.mLo[last] <= band.mHi[last])) {
            return false;
        }
        float xLo = BIG, xHi = -BIG, yLo = BIG, yHi = -BIG;
        for (const std::size_t lane : {at, last}) {
            for (const int m : {mBegin, mEnd}) {
                const float x = std::fma(static_cast<float>(m), band.bx[lane], band.ax[lane]);
                const float y = std::fma(static_cast<float>(m), band.by[lane], band.ay[lane]);
                xLo = std::min(xLo, x);
                xHi = std::max(xHi, x);
                yLo = std::min(yLo, y);
                yHi = std::max(yHi, y);
            }
        }
        const auto voxel = [](float v, int n) {
            return static_cast<int>(std::min(std::max(v, 0.0f), static_cast<float>(n - 1)));
        };
        i0 = std::max(voxel(xLo, p.nx) - 1, 0);
        i1 = std::min(voxel(xHi, p.nx) + 2, p.nx - 1);
        j0 = std::max(voxel(yLo, p.ny) - 1, 0);
        j1 = std::min(voxel(yHi, p.ny) + 2, p.ny - 1);
        return true;
    };
    // Whether no tile of a map lies wholly at or below the window's bottom (mip; at or above its top
    // for minip): then only a lane's saturation can let a vector skip, and a row or chunk tests only
    // that (no box, no bound). What keeps culling nearly free where the window hides nothing (the
    // lung window's bottom is below air).
    const auto hidesNothing = [&](const std::vector<float>& map) {
        if constexpr (BOUND_ABOVE) {
            return *std::min_element(map.begin(), map.end()) > p.cullFloor;
        } else {
            return *std::max_element(map.begin(), map.end()) < p.cullTop;
        }
    };
    constexpr float NO_BOUND = BOUND_ABOVE ? BIG : -BIG;  // cullBy on saturation alone
    // The extreme of a map of tile bounds (TileExtremes::tileBounds, origin tx0, ty0, rows mapRow
    // wide and mapRows high) over the tiles of voxels [i0, i1] x [j0, j1], clipped to the map (which
    // holds every sample already).
    const auto mapBound = [&](const float* map, int tx0, int ty0, int mapRow, int mapRows, int i0, int i1,
                              int j0, int j1) __attribute__((always_inline)) {
        constexpr int S = TileExtremes::TILE_SHIFT;
        const int ax0 = std::max((i0 >> S) - tx0, 0), ax1 = std::min((i1 >> S) - tx0, mapRow - 1);
        const int ay0 = std::max((j0 >> S) - ty0, 0), ay1 = std::min((j1 >> S) - ty0, mapRows - 1);
        float bound = BOUND_ABOVE ? -BIG : BIG;
        for (int ty = ay0; ty <= ay1; ++ty) {
            const float* row = map + static_cast<std::size_t>(ty) * mapRow;
            for (int tx = ax0; tx <= ax1; ++tx) {
                bound = BOUND_ABOVE ? std::max(bound, row[tx]) : std::min(bound, row[tx]);
            }
        }
        return bound;
    };
    if (bandLo <= bandHi && p.rowsAlongX) {
        // Rows along volume x (no rotation, or about x only): every lane of a row crosses plane m at
        // the same y, so the row's y and z interpolation is one float row of the plane, built once
        // with contiguous loads and shared by the row's vectors, which then take two neighbours
        // from it (in L1) instead of four pairs from the volume.
        const hn::Rebind<int16_t, decltype(df)> d16;
        thread_local std::vector<float> planeRows;
        // + a copy of the last voxel, and WINDOW_REGISTERS vectors of padding that a vector's window
        // (below) may load past the row's end (never selected: its lanes' indices stay in the row).
        const std::size_t rowLength =
            static_cast<std::size_t>(p.nx) + 1 + WINDOW_REGISTERS * static_cast<std::size_t>(lanes);
        planeRows.resize(rowLength * PLANES_PER_PASS);
        // Culling: the row bounds' tile rows and slices (this call's only: another render may have
        // other tiles), and whether they hide nothing.
        int rowBoundsKey[4] = {-1, -1, -1, -1};
        bool rowSaturationOnly = false;
        for (int pass = static_cast<int>(bandLo); pass <= static_cast<int>(bandHi); pass += PLANES_PER_PASS) {
            const int passEnd = pass + PLANES_PER_PASS - 1;
            for (int r = 0; r < rows; ++r) {
                int mFirst, mLast;
                // A packed row's vectors past its pixels see nothing: its own vectors only.
                const int liveVectors = (rowPixels(r) + lanes - 1) / lanes;
                if (!visiblePlanes(r, r + 1, 0, liveVectors, pass, passEnd, mFirst, mLast)) {
                    continue;
                }
                const std::size_t row0 = static_cast<std::size_t>(r) * stride;
                const float ayRow = band.ay[row0], byRow = band.by[row0];
                // Culling: the row's vectors decide first, from the row's tiles' bounds over the rows and
                // slices of its planes [mFirst, mLast], so that a row whose every vector skips the pass
                // builds none of its plane rows (and the others only the planes and voxels they walk).
                thread_local std::vector<std::uint8_t> skipVector;
                thread_local std::vector<float> rowBounds;
                int buildLo = 0, buildHi = p.nx - 1;  // the row's voxels a plane row is built over
                if (culling) {
                    const auto rowOf = [&](int m) {
                        return std::min(std::max(std::fma(static_cast<float>(m), byRow, ayRow), 0.0f),
                                        static_cast<float>(p.ny - 1));
                    };
                    const float yA = std::min(rowOf(mFirst), rowOf(mLast));
                    const float yB = std::max(rowOf(mFirst), rowOf(mLast));
                    const int tyA = static_cast<int>(yA) >> TileExtremes::TILE_SHIFT;
                    const int tyB = std::min(static_cast<int>(yB) + 1, p.ny - 1) >> TileExtremes::TILE_SHIFT;
                    const int tilesX = p.cullTiles->tilesX();
                    const int k0 = p.sliceIndex0[static_cast<std::size_t>(mFirst)];
                    const int k1 = p.sliceIndex1[static_cast<std::size_t>(mLast)];
                    // Neighbouring rows of a pass mostly share their tile rows and slices.
                    if (tyA != rowBoundsKey[0] || tyB != rowBoundsKey[1] || k0 != rowBoundsKey[2] ||
                        k1 != rowBoundsKey[3]) {
                        rowBounds.resize(static_cast<std::size_t>(tilesX));
                        p.cullTiles->tileBounds(BOUND_ABOVE, 0, tilesX - 1, tyA, tyB, k0, k1, CULL_MARGIN,
                                                rowBounds.data(), true);
                        rowSaturationOnly = hidesNothing(rowBounds);
                        rowBoundsKey[0] = tyA;
                        rowBoundsKey[1] = tyB;
                        rowBoundsKey[2] = k0;
                        rowBoundsKey[3] = k1;
                    }
                    const bool saturationOnly = rowSaturationOnly;
                    skipVector.assign(static_cast<std::size_t>(rowVectors), 0);
                    int liveFirst = mLast + 1, liveLast = mFirst - 1;
                    int liveLo = p.nx - 1, liveHi = 0;  // the live vectors' voxels (hullBox), for the build
                    for (int k = 0; k < liveVectors; ++k) {
                        int mBegin, mEnd;
                        const std::size_t at = row0 + static_cast<std::size_t>(k) * lanes;
                        if (!visiblePlanes(r, r + 1, k, k + 1, mFirst, mLast, mBegin, mEnd)) {
                            skipVector[static_cast<std::size_t>(k)] = 1;
                            continue;
                        }
                        VF acc = hn::LoadU(df, &band.acc[at]);
                        const VF mLo = hn::LoadU(df, &band.mLo[at]), mHi = hn::LoadU(df, &band.mHi[at]);
                        int i0, i1, j0, j1;
                        const bool boxed =
                            !saturationOnly && hullBox(at, std::min(lanes, rowPixels(r) - k * lanes), mBegin,
                                                       mEnd, i0, i1, j0, j1);
                        const bool skip =
                            saturationOnly ? cullBy(acc, mLo, mHi, NO_BOUND, mBegin, mEnd)
                            : boxed        ? cullBy(acc, mLo, mHi,
                                                    mapBound(rowBounds.data(), 0, 0, tilesX, 1, i0, i1, 0, 0),
                                                    mBegin, mEnd)
                                           : cullPass(acc, mLo, mHi, hn::LoadU(df, &band.ax[at]),
                                                      hn::LoadU(df, &band.bx[at]), hn::LoadU(df, &band.ay[at]),
                                                      hn::LoadU(df, &band.by[at]), mBegin, mEnd);
                        if (skip) {
                            skipVector[static_cast<std::size_t>(k)] = 1;
                            hn::StoreU(acc, df, &band.acc[at]);
                            ++culled;
                            continue;
                        }
                        liveFirst = std::min(liveFirst, mBegin);
                        liveLast = std::max(liveLast, mEnd);
                        liveLo = boxed ? std::min(liveLo, i0) : 0;
                        liveHi = boxed ? std::max(liveHi, i1) : p.nx - 1;
                    }
                    if (liveFirst > liveLast) {
                        continue;
                    }
                    mFirst = liveFirst;
                    mLast = liveLast;
                    buildLo = liveLo;
                    buildHi = liveHi;
                } else if (packed || pixelStride > 1) {
                    // A sparse row's lanes read only the voxels between its first and last lanes'
                    // crossings (hullBox): its plane rows are built over those alone.
                    int i0, i1, j0, j1;
                    if (hullBox(row0, rowPixels(r), mFirst, mLast, i0, i1, j0, j1)) {
                        buildLo = i0;
                        buildHi = i1;
                    }
                }
                for (int m = mFirst; m <= mLast; ++m) {
                    // The same float arithmetic as the vector path: cy = clamp(ay + m by).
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
                    float* HWY_RESTRICT built = &planeRows[static_cast<std::size_t>(m - pass) * rowLength];
                    const VF fyv = hn::Set(df, fy), fzv = hn::Set(df, fz);
                    const auto load = [&](const int16_t* q) HWY_ATTR {
                        return hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(d16, q)));
                    };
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
                    for (; i <= buildHi; ++i) {
                        const float top = a0[i];
                        float value = std::fma(fy, static_cast<float>(a1[i]) - top, top);
                        if (fz != 0.0f) {
                            const float top1 = b0[i];
                            const float upper = std::fma(fy, static_cast<float>(b1[i]) - top1, top1);
                            value = std::fma(fz, upper - value, value);
                        }
                        built[i] = value;
                    }
                    built[p.nx] = built[p.nx - 1];
                }
                for (int k = 0; k < liveVectors; ++k) {
                    int mBegin, mEnd;
                    if ((culling && skipVector[static_cast<std::size_t>(k)] != 0) ||
                        !visiblePlanes(r, r + 1, k, k + 1, mFirst, mLast, mBegin, mEnd)) {
                        continue;
                    }
                    const std::size_t at = row0 + static_cast<std::size_t>(k) * lanes;
                    const VF ax = hn::LoadU(df, &band.ax[at]), bx = hn::LoadU(df, &band.bx[at]);
                    const VF mLo = hn::LoadU(df, &band.mLo[at]), mHi = hn::LoadU(df, &band.mHi[at]);
                    VF acc, acc2, weight;
                    loadAccumulators(at, acc, acc2, weight);
                    const auto cellOf = [&](VF mf, VF& fx) HWY_ATTR {
                        const VF cx = hn::Min(hn::Max(hn::MulAdd(mf, bx, ax), zero), nxm1);
                        const VI i0 = hn::Min(hn::ConvertTo(di, cx), nxm2i);
                        fx = hn::Sub(cx, hn::ConvertTo(df, i0));
                        return i0;
                    };
                    // Where the vector's cells (i0 and i0 + 1 of every lane, on every plane of the
                    // pass) fit in 2 (or WINDOW_REGISTERS) vectors of the row from some `base`, its
                    // two neighbours are picked from those registers by a lane permutation: the same
                    // floats as a gather's (bit for bit), at a fraction of its cost (a 16-lane gather
                    // is the kernel's dearest instruction). Each lane's i0 is monotone in m, so its
                    // least and greatest over the pass are at mBegin and mEnd.
                    int base = 0, span = 1 << 30;
#if HWY_TARGET != HWY_SCALAR
                    {
                        VF unused;
                        const VI first = cellOf(hn::Set(df, static_cast<float>(mBegin)), unused);
                        const VI last = cellOf(hn::Set(df, static_cast<float>(mEnd)), unused);
                        // Only the lanes that hold pixels: a packed row's last vector has empty
                        // lanes past them (tables 0, so i0 0), which would stretch its window.
                        const auto filled = hn::FirstN(
                            di, static_cast<std::size_t>(std::min(lanes, rowPixels(r) - k * lanes)));
                        base = hn::GetLane(hn::MinOfLanes(
                            di, hn::IfThenElse(filled, hn::Min(first, last), hn::Set(di, p.nx))));
                        span = hn::GetLane(hn::MaxOfLanes(
                                   di, hn::IfThenElse(filled, hn::Max(first, last), hn::Set(di, 0)))) +
                               2 - base;
                    }
#endif
                    // The pass's planes with the row's floats base .. base + K lanes - 1 in K
                    // registers: a lane's float i comes from register i / lanes by a lookup of
                    // i % lanes.
                    const auto walkWindow = [&](auto registers) HWY_ATTR {
                        constexpr int K = decltype(registers)::value;
                        const VI baseV = hn::Set(di, base), laneMask = hn::Set(di, lanes - 1);
                        for (int m = mBegin; m <= mEnd; ++m) {
                            const VF mf = hn::Set(df, static_cast<float>(m));
                            VF fx;
                            const VI index = hn::Sub(cellOf(mf, fx), baseV);
                            const float* from = &planeRows[static_cast<std::size_t>(m - pass) * rowLength +
                                                           static_cast<std::size_t>(base)];
                            VF table[K];
                            for (int t = 0; t < K; ++t) {
                                table[t] = hn::LoadU(df, from + t * lanes);
                            }
                            const auto pick = [&](VI i) HWY_ATTR {
                                const auto in = hn::IndicesFromVec(df, hn::And(i, laneMask));
                                VF v = hn::TableLookupLanes(table[0], in);
                                for (int t = 1; t < K; ++t) {
                                    v = hn::IfThenElse(
                                        hn::RebindMask(df, hn::Gt(i, hn::Set(di, t * lanes - 1))),
                                        hn::TableLookupLanes(table[t], in), v);
                                }
                                return v;
                            };
                            const VF a = pick(index);
                            const VF b = pick(hn::Add(index, onei));
                            accumulate(hn::MulAdd(fx, hn::Sub(b, a), a),
                                       hn::And(hn::Ge(mf, mLo), hn::Le(mf, mHi)), m, acc, acc2, weight);
                        }
                    };
                    if (span <= 2 * lanes) {
                        walkWindow(std::integral_constant<int, 2>());
                    } else if (span <= WINDOW_REGISTERS * lanes) {
                        walkWindow(std::integral_constant<int, WINDOW_REGISTERS>());
                    } else {
                        for (int m = mBegin; m <= mEnd; ++m) {
                            const VF mf = hn::Set(df, static_cast<float>(m));
                            VF fx;
                            const VI i0 = cellOf(mf, fx);
                            const float* planeRow =
                                &planeRows[static_cast<std::size_t>(m - pass) * rowLength];
                            const VF a = hn::GatherIndex(df, planeRow, i0);
                            const VF b = hn::GatherIndex(df, planeRow, hn::Add(i0, onei));
                            accumulate(hn::MulAdd(fx, hn::Sub(b, a), a),
                                       hn::And(hn::Ge(mf, mLo), hn::Le(mf, mHi)), m, acc, acc2, weight);
                        }
                    }
                    storeAccumulators(at, acc, acc2, weight);
                }
            }
        }
    } else if (bandLo <= bandHi) {
        // Any other view, in chunks of the band (its rows x CHUNK_PIXELS columns), a plane at a time.
        // Where a chunk's rays meet the plane in a compact footprint, the plane's z interpolation over
        // the footprint's bounding box goes once into a float scratch, and each sample gathers two
        // x-pairs of floats from it (two 64-bit gathers a row of samples: half the gathered elements
        // of four int16 pairs); a grazing footprint, or the portable scalar target, reads the four
        // int16 pairs straight from the volume.
        const int chunkVectors = std::max(1, CHUNK_PIXELS / lanes);
        // The vectors any row of the band fills (a packed band's rows hold their pixels first).
        int bandVectors = 0;
        for (int r = 0; r < rows; ++r) {
            bandVectors = std::max(bandVectors, (rowPixels(r) + lanes - 1) / lanes);
        }
        for (int pass = static_cast<int>(bandLo); pass <= static_cast<int>(bandHi); pass += PLANES_PER_PASS) {
            const int passEnd = pass + PLANES_PER_PASS - 1;
            for (int c0 = 0; c0 < bandVectors; c0 += chunkVectors) {
                const int c1 = std::min(bandVectors, c0 + chunkVectors);
                int mFirst, mLast;
                if (!visiblePlanes(0, rows, c0, c1, pass, passEnd, mFirst, mLast)) {
                    continue;
                }
                // Culling: the chunk's vectors decide first, so that a chunk whose every vector skips
                // the pass builds no scratch (and the others only the planes they walk).
                const int chunkWidth = c1 - c0;
                // A convex chunk's samples on planes [mFirst, mLast] lie in the bounding box of its
                // footprints on the two (each crossing is affine in m): one map of tile bounds over
                // it for the lanes' tests; other chunks test each vector's box.
                thread_local std::vector<std::uint8_t> skipVector;
                thread_local std::vector<float> chunkBounds;
                if (culling) {
                    const int ua = c0 * lanes, ub = std::min(c1 * lanes, p.width) - 1;
                    Footprint fa, fb;
                    const bool mapped = !packed &&
                                        footprintIsConvex(e, pixelStride, v0, v0 + rows - 1, ua, ub) &&
                                        chunkFootprint(p, band, stride, rows, ua, ub, mFirst, fa) &&
                                        chunkFootprint(p, band, stride, rows, ua, ub, mLast, fb);
                    int tx0 = 0, ty0 = 0, mapRow = 0, mapSize = 0;
                    if (mapped) {
                        constexpr int S = TileExtremes::TILE_SHIFT;
                        tx0 = std::min(fa.x0, fb.x0) >> S;
                        ty0 = std::min(fa.y0, fb.y0) >> S;
                        const int tx1 = std::min(std::max(fa.x1, fb.x1) + 1, p.nx - 1) >> S;
                        const int ty1 = std::min(std::max(fa.y1, fb.y1) + 1, p.ny - 1) >> S;
                        mapRow = tx1 - tx0 + 1;
                        mapSize = mapRow * (ty1 - ty0 + 1);
                        chunkBounds.resize(static_cast<std::size_t>(mapSize));
                        p.cullTiles->tileBounds(
                            BOUND_ABOVE, tx0, tx1, ty0, ty1, p.sliceIndex0[static_cast<std::size_t>(mFirst)],
                            p.sliceIndex1[static_cast<std::size_t>(mLast)], CULL_MARGIN, chunkBounds.data());
                    }
                    const bool saturationOnly = mapped && hidesNothing(chunkBounds);
                    const int k0 = p.sliceIndex0[static_cast<std::size_t>(mFirst)];
                    const int k1 = p.sliceIndex1[static_cast<std::size_t>(mLast)];
                    skipVector.assign(static_cast<std::size_t>(rows * chunkWidth), 0);
                    int liveFirst = mLast + 1, liveLast = mFirst - 1;
                    for (int r = 0; r < rows; ++r) {
                        for (int k = c0; k < c1; ++k) {
                            int mBegin, mEnd;
                            const std::size_t at =
                                static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(k) * lanes;
                            if (!visiblePlanes(r, r + 1, k, k + 1, mFirst, mLast, mBegin, mEnd)) {
                                skipVector[static_cast<std::size_t>(r * chunkWidth + k - c0)] = 1;
                                continue;
                            }
                            VF acc = hn::LoadU(df, &band.acc[at]);
                            const VF mLo = hn::LoadU(df, &band.mLo[at]), mHi = hn::LoadU(df, &band.mHi[at]);
                            const VF ax = hn::LoadU(df, &band.ax[at]), bx = hn::LoadU(df, &band.bx[at]);
                            const VF ay = hn::LoadU(df, &band.ay[at]), by = hn::LoadU(df, &band.by[at]);
                            int i0, i1, j0, j1;
                            bool skip;
                            if (saturationOnly) {
                                skip = cullBy(acc, mLo, mHi, NO_BOUND, mBegin, mEnd);
                            } else if (hullBox(at, std::min(lanes, rowPixels(r) - k * lanes), mBegin, mEnd,
                                               i0, i1, j0, j1)) {
                                const float bound =
                                    mapped ? mapBound(chunkBounds.data(), tx0, ty0, mapRow, mapSize / mapRow,
                                                      i0, i1, j0, j1)
                                    : BOUND_ABOVE
                                        ? static_cast<float>(p.cullTiles->greatest(i0, i1, j0, j1, k0, k1)) +
                                              CULL_MARGIN
                                        : static_cast<float>(p.cullTiles->least(i0, i1, j0, j1, k0, k1)) -
                                              CULL_MARGIN;
                                skip = cullBy(acc, mLo, mHi, bound, mBegin, mEnd);
                            } else {
                                skip = cullPass(acc, mLo, mHi, ax, bx, ay, by, mBegin, mEnd);
                            }
                            if (skip) {
                                skipVector[static_cast<std::size_t>(r * chunkWidth + k - c0)] = 1;
                                hn::StoreU(acc, df, &band.acc[at]);
                                ++culled;
                                continue;
                            }
                            liveFirst = std::min(liveFirst, mBegin);
                            liveLast = std::max(liveLast, mEnd);
                        }
                    }
                    if (liveFirst > liveLast) {
                        continue;
                    }
                    mFirst = liveFirst;
                    mLast = liveLast;
                }
                const int uA = c0 * lanes, uB = std::min(c1 * lanes, p.width) - 1;
                // A packed chunk is no rectangle of pixels: it reads the volume.
                const bool convex = !packed && footprintIsConvex(e, pixelStride, v0, v0 + rows - 1, uA, uB);
                // How each plane of the pass is read: skipped (no ray of the chunk meets the volume
                // there), from its scratch (built first, all of them), or from the volume.
                enum class Read { Skip, Scratch, Volume };
                Read read[PLANES_PER_PASS];
                Footprint footprints[PLANES_PER_PASS];
                for (int m = mFirst; m <= mLast; ++m) {
                    const int i = m - pass;
                    if (convex && !chunkFootprint(p, band, stride, rows, uA, uB, m, footprints[i])) {
                        read[i] = Read::Skip;
                        continue;
                    }
                    const bool compact =
                        footprints[i].width() * footprints[i].height() <= SCRATCH_AREA * rows * (uB - uA + 1);
                    read[i] = p.footprintScratch && HWY_TARGET != HWY_SCALAR && convex && compact
                                  ? Read::Scratch
                                  : Read::Volume;
#if HWY_TARGET != HWY_SCALAR
                    if (read[i] == Read::Scratch) {
                        buildScratch(df, p, m, footprints[i], band.scratch[static_cast<std::size_t>(i)]);
                    }
#endif
                }
                // Then each vector walks the pass's planes with its accumulators in registers.
                for (int r = 0; r < rows; ++r) {
                    for (int k = c0; k < c1; ++k) {
                        int mBegin, mEnd;
                        if ((culling && skipVector[static_cast<std::size_t>(r * chunkWidth + k - c0)] != 0) ||
                            !visiblePlanes(r, r + 1, k, k + 1, mFirst, mLast, mBegin, mEnd)) {
                            continue;
                        }
                        const std::size_t at =
                            static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(k) * lanes;
                        const VF ax = hn::LoadU(df, &band.ax[at]), bx = hn::LoadU(df, &band.bx[at]);
                        const VF ay = hn::LoadU(df, &band.ay[at]), by = hn::LoadU(df, &band.by[at]);
                        const VF mLo = hn::LoadU(df, &band.mLo[at]), mHi = hn::LoadU(df, &band.mHi[at]);
                        VF acc, acc2, weight;
                        loadAccumulators(at, acc, acc2, weight);
                        for (int m = mBegin; m <= mEnd; ++m) {
                            const int i = m - pass;
                            if (read[i] == Read::Skip) {
                                continue;
                            }
                            const VF mf = hn::Set(df, static_cast<float>(m));
                            const VF cx = hn::Min(hn::Max(hn::MulAdd(mf, bx, ax), zero), nxm1);
                            const VF cy = hn::Min(hn::Max(hn::MulAdd(mf, by, ay), zero), nym1);
                            VF value;
#if HWY_TARGET != HWY_SCALAR
                            if (read[i] == Read::Scratch) {
                                value = scratchSample(df, band.scratch[static_cast<std::size_t>(i)],
                                                      footprints[i], cx, cy, nxm2i);
                            } else
#endif
                            {
                                value = volumeSample(df, p, m, cx, cy, nxm2i, nym1i, nxi);
                            }
                            accumulate(value, hn::And(hn::Ge(mf, mLo), hn::Le(mf, mHi)), m, acc, acc2,
                                       weight);
                        }
                        storeAccumulators(at, acc, acc2, weight);
                    }
                }
            }
        }
    }

    if (culled > 0 && p.culledPasses != nullptr) {
        p.culledPasses->fetch_add(culled, std::memory_order_relaxed);
    }

    // The results.
    for (int r = 0; r < rows; ++r) {
        float* HWY_RESTRICT row = out + static_cast<std::size_t>(v0 + r) * p.width;
        for (int k = 0; k < rowVectors && k * lanes < rowPixels(r); ++k) {
            const int u0 = k * lanes;
            const std::size_t at = static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(u0);
            const VF acc = hn::LoadU(df, &band.acc[at]);
            VF result = acc;
            if constexpr (MODE == CastMode::MinHu || MODE == CastMode::KnotMinHu) {
                result = hn::IfThenElse(hn::Ge(acc, hn::Set(df, 1.0e29f)), noSample, acc);
            } else if constexpr (MODE == CastMode::MeanHu || MODE == CastMode::WeightedMeanHu ||
                                 MODE == CastMode::KnotMeanHu) {
                const VF acc2 = hn::LoadU(df, &band.acc2[at]);
                result = hn::IfThenElse(hn::Gt(acc2, zero), hn::Div(acc, acc2), noSample);
            }
            const int count = std::min(lanes, rowPixels(r) - u0);
            if (packed) {
                // Back to the pixels the lanes were packed from.
                float values[64];
                hn::StoreU(result, df, values);
                const int32_t* cols = &band.columns[at];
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

void CastRowsImpl(const CastPlan& p, int eye, int v0, int v1, float* out, const std::uint8_t* mask) {
    switch (p.mode) {
        case CastMode::MaxHu:
            return CastRowsMode<CastMode::MaxHu>(p, eye, v0, v1, out, mask);
        case CastMode::MinHu:
            return CastRowsMode<CastMode::MinHu>(p, eye, v0, v1, out, mask);
        case CastMode::MeanHu:
            return CastRowsMode<CastMode::MeanHu>(p, eye, v0, v1, out, mask);
        case CastMode::WeightedMeanHu:
            return CastRowsMode<CastMode::WeightedMeanHu>(p, eye, v0, v1, out, mask);
        case CastMode::WeightedMaxDisplay:
            return CastRowsMode<CastMode::WeightedMaxDisplay>(p, eye, v0, v1, out, mask);
        case CastMode::KnotMaxHu:
            return CastRowsMode<CastMode::KnotMaxHu>(p, eye, v0, v1, out, mask);
        case CastMode::KnotMinHu:
            return CastRowsMode<CastMode::KnotMinHu>(p, eye, v0, v1, out, mask);
        case CastMode::KnotMeanHu:
            return CastRowsMode<CastMode::KnotMeanHu>(p, eye, v0, v1, out, mask);
    }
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

void castRows(const CastPlan& plan, int eye, int v0, int v1, float* out, const std::uint8_t* castMask) {
    HWY_DYNAMIC_DISPATCH(CastRowsImpl)(plan, eye, v0, v1, out, castMask);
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
