// One row of a refined render's interpolated cells (CellRowInterpolation.hpp), a vector of pixels
// at a time: the vector's cells' left values and steps are loaded once and spread to their pixels
// by a lane lookup, the pixels cast or sampled are kept by a blend.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "render/cpu/CellRowInterpolation.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cstdint>
#include <span>

#include "render/WindowMap.hpp"
#include "render/cpu/CellRowInterpolation.hpp"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void InterpolateCellRowImpl(const float* left, const float* step, const std::uint8_t* flags, int width,
                            int scale, bool sampleRow, int bits, const KeptPixels& kept,
                            std::uint16_t* pixels) {
    const float countScale = bits == 16 ? 65535.0f : 255.0f;
    // A kept pixel's count: windowMap's own (or a display value rounded as quantizeDisplay does).
    const auto keptCount = [&](int x) {
        const float v = kept.cast[x];
        if (kept.display) {
            return static_cast<std::uint16_t>(static_cast<int>(v * countScale + 0.5f));
        }
        std::uint16_t count = 0;
        windowMap(std::span<const float>(&v, 1), kept.window, bits, std::span<std::uint16_t>(&count, 1));
        return count;
    };
    // The scalar form, for the row's tail (and the whole row where a vector holds no whole cells);
    // the vectors below compute the same expression (their MulAdd unfused where the target has no
    // FMA, so a pixel may round a count apart: interpolated pixels need only lie within their cell).
    const auto one = [&](int x) {
        const int i = x / scale, k = x - i * scale;
        if (flags[x] != 0 || (sampleRow && k == 0)) {
            pixels[x] = keptCount(x);
            return;
        }
        const float g = std::clamp(std::fma(static_cast<float>(k), step[i], left[i]), 0.0f, 1.0f);
        pixels[x] = static_cast<std::uint16_t>(static_cast<int>(g * countScale + 0.5f));
    };
    int x = 0;
#if HWY_TARGET != HWY_SCALAR
    const hn::ScalableTag<float> df;
    const hn::RebindToSigned<decltype(df)> di;
    const hn::Rebind<std::uint16_t, decltype(df)> d16;
    const hn::Rebind<std::uint8_t, decltype(df)> d8;
    const int lanes = static_cast<int>(hn::Lanes(df));
    if (lanes % scale == 0) {
        const int shift = scale == 4 ? 2 : 1;
        const auto lane = hn::Iota(di, 0);
        const auto cellOfLane = hn::IndicesFromVec(df, hn::ShiftRightSame(lane, shift));
        const auto k = hn::And(lane, hn::Set(di, scale - 1));
        const auto kf = hn::ConvertTo(df, k);
        const auto sample = hn::RebindMask(df, hn::Eq(k, hn::Zero(di)));
        const auto zero = hn::Zero(df), unit = hn::Set(df, 1.0f), countV = hn::Set(df, countScale);
        const auto half = hn::Set(df, 0.5f);
        // windowMap's arithmetic a vector at a time (WindowMap.cpp): the same float level and
        // 1 / width, its std::max(0, g) and std::min(g, 1) as the same comparisons (a NaN g takes 0,
        // as there), Mul and Add unfused (this file is compiled without FMA contraction, as
        // WindowMap.cpp is for the baseline target, so that the products round alike).
        const auto level = hn::Set(df, static_cast<float>(kept.window.level));
        const auto invWidth = hn::Set(df, static_cast<float>(1.0 / kept.window.width));
        const auto noSample = hn::Set(df, -1.0e29f);
        const auto keptCounts = [&](hn::Vec<decltype(df)> v) HWY_ATTR {
            if (kept.display) {
                return hn::ConvertTo(di, hn::Add(hn::Mul(v, countV), half));
            }
            auto g = hn::Add(hn::Mul(hn::Sub(v, level), invWidth), half);
            g = hn::IfThenElse(hn::Lt(zero, g), g, zero);
            g = hn::IfThenElse(hn::Lt(unit, g), unit, g);
            const auto s = hn::IfThenElseZero(hn::Gt(v, noSample), countV);
            return hn::ConvertTo(di, hn::Add(hn::Mul(g, s), half));
        };
        const auto interpolated = [&](int x0) HWY_ATTR {
            const int i = x0 / scale;
            const auto l = hn::TableLookupLanes(hn::LoadU(df, left + i), cellOfLane);
            const auto s = hn::TableLookupLanes(hn::LoadU(df, step + i), cellOfLane);
            const auto g = hn::Min(hn::Max(hn::MulAdd(kf, s, l), zero), unit);
            return hn::ConvertTo(di, hn::MulAdd(g, countV, half));
        };
        // Most vectors are all interpolated or (a flagged run) all kept: each does only its own part.
        for (; x + lanes <= width; x += lanes) {
            auto keep = hn::RebindMask(df, hn::Ne(hn::PromoteTo(di, hn::LoadU(d8, flags + x)), hn::Zero(di)));
            if (sampleRow) {
                keep = hn::Or(keep, sample);
            }
            hn::Vec<decltype(di)> merged;
            if (hn::AllFalse(df, keep)) {
                merged = interpolated(x);
            } else if (hn::AllTrue(df, keep)) {
                merged = keptCounts(hn::LoadU(df, kept.cast + x));
            } else {
                merged = hn::IfThenElse(hn::RebindMask(di, keep), keptCounts(hn::LoadU(df, kept.cast + x)),
                                        interpolated(x));
            }
            hn::StoreU(hn::DemoteTo(d16, merged), d16, pixels + x);
        }
    }
#endif
    for (; x < width; ++x) {
        one(x);
    }
}

}  // namespace HWY_NAMESPACE
}  // namespace slabcast::render::cpu
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace slabcast::render::cpu {

HWY_EXPORT(InterpolateCellRowImpl);

void interpolateCellRow(const float* left, const float* step, const std::uint8_t* flags, int width, int scale,
                        bool sampleRow, int bits, const KeptPixels& kept, std::uint16_t* pixels) {
    HWY_DYNAMIC_DISPATCH(InterpolateCellRowImpl)
    (left, step, flags, width, scale, sampleRow, bits, kept, pixels);
}

}  // namespace slabcast::render::cpu
#endif
