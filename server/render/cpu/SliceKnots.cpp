#include "render/cpu/SliceKnots.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace slabcast::render::cpu {

namespace {

// The knot mode of a plane mode; false: none.
bool knotMode(CastMode mode, CastMode& knot) {
    switch (mode) {
        case CastMode::MaxHu:
            knot = CastMode::KnotMaxHu;
            return true;
        case CastMode::MinHu:
            knot = CastMode::KnotMinHu;
            return true;
        case CastMode::MeanHu:
        case CastMode::WeightedMeanHu:
            knot = CastMode::KnotMeanHu;
            return true;
        default:
            return false;
    }
}

// The smallest weight a slab's last plane may have (relative to its first) for the knots' absolute
// weights: beyond it the plane plan's per-ray relative weights are kept.
constexpr double LEAST_WEIGHT = 1e-20;

}  // namespace

bool toSliceKnots(CastPlan& p, double sliceSpacingMm) {
    CastMode knot;
    if (!knotMode(p.mode, knot) || p.planeCount <= 1 || !(sliceSpacingMm > 0)) {
        return false;
    }
    const std::int64_t sliceSize = static_cast<std::int64_t>(p.nx) * p.ny;
    const auto count = static_cast<std::size_t>(p.planeCount);
    const double decay = p.mode == CastMode::WeightedMeanHu ? static_cast<double>(p.decay) : 1.0;
    if (std::pow(decay, p.planeCount - 1) < LEAST_WEIGHT) {
        return false;
    }
    // The slices the planes read: k0 (and k0 + 1 where the weight is not 0).
    int kLo = p.nz, kHi = -1;
    for (std::size_t m = 0; m < count; ++m) {
        const int k0 = static_cast<int>(p.slice0[m] / sliceSize);
        const int k1 = static_cast<int>(p.slice1[m] / sliceSize);
        kLo = std::min(kLo, k0);
        kHi = std::max(kHi, p.sliceWeight[m] != 0.0f ? k1 : k0);
    }
    const int knots = kHi - kLo + 1;
    if (knots >= p.planeCount) {
        return false;
    }
    const auto kn = static_cast<std::size_t>(knots);
    std::vector<std::uint8_t> self(kn, 0), gap(kn, 0);
    std::vector<float> lo(kn, 1.0f), hi(kn, 0.0f);
    std::vector<double> weight(kn, 0.0);
    double planeWeight = 1.0;
    for (std::size_t m = 0; m < count; ++m, planeWeight *= decay) {
        const int k0 = static_cast<int>(p.slice0[m] / sliceSize) - kLo;
        const float w = p.sliceWeight[m];
        const auto i = static_cast<std::size_t>(k0);
        if (w == 0.0f) {
            self[i] = 1;
            weight[i] += planeWeight;
            continue;
        }
        // The gap between knots k0 and k0 + 1 is gap k0 + 1; w is the weight of its upper knot.
        gap[i + 1] = 1;
        lo[i + 1] = std::min(lo[i + 1], w);
        hi[i + 1] = std::max(hi[i + 1], w);
        weight[i] += planeWeight * (1.0 - w);
        weight[i + 1] += planeWeight * w;
    }

    p.mode = knot;
    p.planeCount = knots;
    p.dz = sliceSpacingMm;
    p.planeZ0 = (kLo + 0.5 - p.nz * 0.5) * sliceSpacingMm;  // slice kLo's centre
    p.slice0.resize(kn);
    p.slice1.resize(kn);
    p.sliceWeight.assign(kn, 0.0f);
    p.knotWeight.resize(kn);
    for (std::size_t k = 0; k < kn; ++k) {
        p.slice0[k] = p.slice1[k] = (kLo + static_cast<std::int64_t>(k)) * sliceSize;
        p.knotWeight[k] = static_cast<float>(weight[k]);
    }
    p.knotSelf = std::move(self);
    p.knotGap = std::move(gap);
    p.knotLo = std::move(lo);
    p.knotHi = std::move(hi);
    // The eyes' front-of-eye plane ranges, for the knots' planes (CpuRenderer's makePlan).
    for (CastEye& c : p.eyes) {
        c.zeta0 = p.planeZ0 - c.eyeMm[2];
        const double cross = std::clamp(-c.zeta0 / p.dz, -1e7, 1e7);
        c.frontLo = std::floor(cross) + 1;
        c.frontHi = std::ceil(cross) - 1;
    }
    return true;
}

double sliceDriftVoxels(const CastPlan& p, double sliceSpacingMm) {
    double drift = 0;
    for (const CastEye& e : p.eyes) {
        int sign = 0;
        for (const int v : {0, p.height - 1}) {
            for (const int u : {0, p.width - 1}) {
                double d[3];
                pixelRay(e, u, v, d);
                const int s = zDirection(d, 1e-9);
                if (s == 0 || (sign != 0 && s != sign)) {
                    return std::numeric_limits<double>::infinity();
                }
                sign = s;
                const double gap = sliceSpacingMm / std::abs(d[2]);
                drift = std::max({drift, gap * std::abs(d[0]) / p.sx, gap * std::abs(d[1]) / p.sy});
            }
        }
    }
    return drift;
}

}  // namespace slabcast::render::cpu
