// A chunk's footprint on a plane (ChunkPath-inl.h, and its culling in WindowCull-inl.h): where a
// chunk's samples on one plane can fall, the plane's z interpolation over it in a float scratch,
// and a sample from that scratch. Per Highway target (see CastContext-inl.h).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "render/cpu/CastPlan.hpp"

#if defined(SLABCAST_RENDER_CPU_KERNEL_CHUNK_FOOTPRINT_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef SLABCAST_RENDER_CPU_KERNEL_CHUNK_FOOTPRINT_INL_H_
#undef SLABCAST_RENDER_CPU_KERNEL_CHUNK_FOOTPRINT_INL_H_
#else
#define SLABCAST_RENDER_CPU_KERNEL_CHUNK_FOOTPRINT_INL_H_
#endif

#include <hwy/highway.h>

#include "render/cpu/kernel/CastContext-inl.h"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {

// The voxel-index box [x0, x1] x [y0, y1] that a chunk's samples on one plane can fall in, clamped to
// the volume; the scratch holds one more column and row (the +1 neighbours).
struct Footprint {
    int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    // Every sample on the plane lies inside [0, nx - 1] x [0, ny - 1], where clamping changes nothing.
    bool interior = false;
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

// The footprint of a convex chunk (the band's rows x columns [ua, ub]) on plane m, from its corner
// pixels' ray tables (the same float arithmetic as the lanes', with a margin for the interior's
// rounding); false when it misses the box.
inline bool chunkFootprint(const CastContext& c, int ua, int ub, int m, Footprint& fp) {
    constexpr float MARGIN = 0.01f;
    const CastPlan& p = c.p;
    float xMin = BIG, xMax = -BIG, yMin = BIG, yMax = -BIG;
    const float mf = static_cast<float>(m);
    for (int r : {0, c.rows - 1}) {
        for (int u : {ua, ub}) {
            const std::size_t at = static_cast<std::size_t>(r) * c.stride + static_cast<std::size_t>(u);
            const float x = std::fma(mf, c.band.bx[at], c.band.ax[at]);
            const float y = std::fma(mf, c.band.by[at], c.band.ay[at]);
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
    fp.interior = xMin - MARGIN >= 0.0f && yMin - MARGIN >= 0.0f &&
                  xMax + MARGIN <= static_cast<float>(p.nx - 1) &&
                  yMax + MARGIN <= static_cast<float>(p.ny - 1);
    fp.x0 = clampIndex(xMin - MARGIN, p.nx);
    fp.x1 = clampIndex(xMax + MARGIN, p.nx);
    fp.y0 = clampIndex(yMin - MARGIN, p.ny);
    fp.y1 = clampIndex(yMax + MARGIN, p.ny);
    return true;
}

#if HWY_TARGET != HWY_SCALAR
// The z interpolation of planes ms[0 .. count) over one footprint (and one more column and row,
// clamped at the volume's edge), row-major with the footprint's width, one scratch a plane: planes
// of the same two slices (slice0 alike, and so slice1; three a slice at the default sampling), so
// that each voxel's two int16 are loaded, converted and differenced once for all of them. A voxel's
// float is MulAdd(fz, b - a, a) whatever the group or the box (fz 0 gives a itself), so a sample has
// the same bits however its plane was built.
inline void buildScratches(const CastPlan& p, const int* ms, int count, const Footprint& fp,
                           std::vector<float>* const* outs) {
    const DF df;
    const DI di;
    const hn::Rebind<int16_t, DF> d16;
    const int lanes = static_cast<int>(hn::Lanes(df));
    const int sw = fp.width(), sh = fp.height();
    float* out[PLANES_PER_PASS];
    float fz[PLANES_PER_PASS];
    int pair = 0;  // the plane whose two slices the group reads
    // A row and two vectors of slack past the last row: a windowed sample (scratchSample) loads two
    // vectors from the starts of three rows, the last of which may lie past the footprint (never
    // selected).
    for (int k = 0; k < count; ++k) {
        outs[k]->resize(static_cast<std::size_t>(sw) * (sh + 1) + 2 * static_cast<std::size_t>(lanes));
        out[k] = outs[k]->data();
        fz[k] = p.sliceWeight[static_cast<std::size_t>(ms[k])];
        pair = fz[k] != 0.0f ? k : pair;
    }
    const int16_t* s0 = p.voxels + p.slice0[static_cast<std::size_t>(ms[pair])];
    const int16_t* s1 = p.voxels + p.slice1[static_cast<std::size_t>(ms[pair])];
    const int inside = std::min(sw, p.nx - fp.x0);
    const auto load = [&](const int16_t* q)
                          HWY_ATTR { return hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(d16, q))); };
    const hn::CappedTag<float, 1> d1;
    for (int j = 0; j < sh; ++j) {
        const std::size_t row = static_cast<std::size_t>(std::min(fp.y0 + j, p.ny - 1)) * p.nx + fp.x0;
        const int16_t* a = s0 + row;
        const int16_t* b = s1 + row;
        const std::size_t start = static_cast<std::size_t>(j) * sw;
        const auto interpolate = [&](int at) HWY_ATTR {
            const auto lo = load(a + at);
            const auto d = hn::Sub(load(b + at), lo);
            for (int k = 0; k < count; ++k) {
                hn::StoreU(hn::MulAdd(hn::Set(df, fz[k]), d, lo), df, out[k] + start + at);
            }
        };
        int i = 0;
        for (; i + lanes <= inside; i += lanes) {
            interpolate(i);
        }
        if (i < inside && inside >= lanes) {
            interpolate(inside - lanes);
            i = inside;
        }
        for (; i < inside; ++i) {
            const auto lo = hn::Set(d1, static_cast<float>(a[i]));
            const auto d = hn::Sub(hn::Set(d1, static_cast<float>(b[i])), lo);
            for (int k = 0; k < count; ++k) {
                out[k][start + i] = hn::GetLane(hn::MulAdd(hn::Set(d1, fz[k]), d, lo));
            }
        }
        for (; i < sw; ++i) {
            for (int k = 0; k < count; ++k) {
                out[k][start + i] = out[k][start + inside - 1];
            }
        }
    }
}

// Lane i of the pair of registers (lo, hi): lo's lane i below `lanes`, else hi's lane i - lanes.
// The same floats as a gather of them, bit for bit. AVX-512 has one instruction for it.
HWY_INLINE VF pickOfTwo(VF lo, VF hi, VI index) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
    return VF{_mm512_permutex2var_ps(lo.raw, index.raw, hi.raw)};
#else
    const DF df;
    const DI di;
    const int lanes = static_cast<int>(hn::Lanes(df));
    const auto in = hn::IndicesFromVec(df, hn::And(index, hn::Set(di, lanes - 1)));
    return hn::IfThenElse(hn::RebindMask(df, hn::Gt(index, hn::Set(di, lanes - 1))),
                          hn::TableLookupLanes(hi, in), hn::TableLookupLanes(lo, in));
#endif
}

// Scratch row `row`'s x interpolation for every lane: its floats from `from` .. `from` + 2 lanes - 1
// in two registers, each lane's pair (i, i + 1) picked by `index` (i - from).
HWY_INLINE VF windowRow(const float* from, VI index, VF fx) {
    const DF df;
    const DI di;
    const VF lo = hn::LoadU(df, from), hi = hn::LoadU(df, from + hn::Lanes(df));
    const VF a = pickOfTwo(lo, hi, index);
    const VF b = pickOfTwo(lo, hi, hn::Add(index, hn::Set(di, 1)));
    return hn::MulAdd(fx, hn::Sub(b, a), a);
}

// Rows (jLo + rowStep) and (jLo + rowStep + 1)'s x interpolation for every lane, where its cells
// fit one vector of each row from the window's start: rows jLo, jLo + 1, jLo + 2 in one register
// each, and a lane's pair picked from its own two rows by one permutation of two of them (`index`
// plus a vector for the lanes one row down). The same floats as windowRow's of those rows.
HWY_INLINE void narrowRows(const float* first, std::size_t width, VI index, VI rowStep, VF fx, VF& r0,
                           VF& r1) {
    const DF df;
    const DI di;
    const VF rowA = hn::LoadU(df, first), rowB = hn::LoadU(df, first + width),
             rowC = hn::LoadU(df, first + 2 * width);
    const VI at = hn::Add(index, hn::Mul(rowStep, hn::Set(di, static_cast<int>(hn::Lanes(df)))));
    const VI next = hn::Add(at, hn::Set(di, 1));
    const VF a0 = pickOfTwo(rowA, rowB, at), b0 = pickOfTwo(rowA, rowB, next);
    const VF a1 = pickOfTwo(rowB, rowC, at), b1 = pickOfTwo(rowB, rowC, next);
    r0 = hn::MulAdd(fx, hn::Sub(b0, a0), a0);
    r1 = hn::MulAdd(fx, hn::Sub(b1, a1), a1);
}

// One sample a lane, bilinear in the scratch. A rotated view's row of lanes crosses a plane along a
// short line: where its cells (i0 and i0 + 1) fit in two vectors of a scratch row from `xBase` (the
// vector's least i0 over the pass, ChunkPath-inl.h; negative: they do not; `narrow`: in one vector)
// and its rows j0 in two neighbouring rows (a row's y drifts about a voxel over a vector), the
// x-pairs come from contiguous loads by lane permutation, as the row path's do; otherwise as 64-bit
// gathers of the x-pairs
// (i0, i0 + 1) of rows j0 and j0 + 1, split into their first and second floats. Both give the same
// floats and the same arithmetic for every lane with a sample, whose cell lies in the footprint.
// Lanes without one pick any float of the window, or are clamped into the scratch for the gathers
// (their value is masked out later).
HWY_INLINE VF scratchSample(const float* scratch, const Footprint& fp, VF cx, VF cy, VI nxm2i, int xBase,
                            bool narrow) {
    const DF df;
    const DI di;
    const hn::Repartition<int64_t, DF> d64;
    const hn::Half<DI> dh;
    if (xBase >= 0) {
        const VI i0 = hn::Min(truncateInRange(cx), nxm2i);
        const VI j0 = truncateInRange(cy);
        // The lanes cross the plane in order along a line, so their least j0 is the first's or the
        // last's (no reduction); the check makes it exact whatever the rounding did, and keeps the
        // rows read inside the scratch.
        const int jLo = std::min(hn::GetLane(j0), hn::ExtractLane(j0, hn::Lanes(di) - 1));
        const VI rowStep = hn::Sub(j0, hn::Set(di, jLo));
        const hn::RebindToUnsigned<DI> du;
        if (jLo >= fp.y0 && jLo <= fp.y1 &&
            hn::AllTrue(du, hn::Lt(hn::BitCast(du, rowStep), hn::Set(du, 2u)))) {
            // A lane with a sample has x0 <= i0 and xBase <= i0, so its index is within the window;
            // the clamp keeps the loads inside the scratch and its slack.
            // (By value: std::clamp's reference made the compiler pick a pointer and load through it.)
            const int base = std::min(std::max(xBase, fp.x0), fp.x1);
            const VI index = hn::Sub(i0, hn::Set(di, base));
            const VF fx = hn::Sub(cx, hn::ConvertTo(df, i0));
            const VF fy = hn::Sub(cy, hn::ConvertTo(df, j0));
            const std::size_t width = static_cast<std::size_t>(fp.width());
            const float* first = scratch + static_cast<std::size_t>(jLo - fp.y0) * width +
                                 static_cast<std::size_t>(base - fp.x0);
            if (narrow) {
                VF r0, r1;
                narrowRows(first, width, index, rowStep, fx, r0, r1);
                return hn::MulAdd(fy, hn::Sub(r1, r0), r0);
            }
            // All three rows, whether or not a lane is on the third: no branch to mispredict.
            const VF rowA = windowRow(first, index, fx);
            const VF rowB = windowRow(first + width, index, fx);
            const VF rowC = windowRow(first + 2 * width, index, fx);
            const auto lower = hn::RebindMask(df, hn::Eq(rowStep, hn::Zero(di)));
            const VF r0 = hn::IfThenElse(lower, rowA, rowB);
            const VF r1 = hn::IfThenElse(lower, rowB, rowC);
            return hn::MulAdd(fy, hn::Sub(r1, r0), r0);
        }
    }
    const VI x0 = hn::Set(di, fp.x0), x1 = hn::Set(di, fp.x1), y0 = hn::Set(di, fp.y0),
             y1 = hn::Set(di, fp.y1);
    const VI i0 = hn::Min(hn::Max(hn::Min(truncateInRange(cx), nxm2i), x0), x1);
    const VF fx = hn::Sub(cx, hn::ConvertTo(df, i0));
    const VI j0 = hn::Min(hn::Max(truncateInRange(cy), y0), y1);
    const VF fy = hn::Sub(cy, hn::ConvertTo(df, j0));
    const VI offset =
        hn::ShiftLeft<2>(hn::Add(hn::Mul(hn::Sub(j0, y0), hn::Set(di, fp.width())), hn::Sub(i0, x0)));
    const auto lo = hn::PromoteTo(d64, hn::LowerHalf(dh, offset));
    const auto hi = hn::PromoteTo(d64, hn::UpperHalf(dh, offset));
    const auto next = hn::Set(d64, static_cast<int64_t>(fp.width()) * 4);
    const int64_t* base = reinterpret_cast<const int64_t*>(scratch);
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

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#endif  // SLABCAST_RENDER_CPU_KERNEL_CHUNK_FOOTPRINT_INL_H_
