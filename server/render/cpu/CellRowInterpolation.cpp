// One row of a refined render's interpolated cells (CellRowInterpolation.hpp), a vector of pixels
// at a time: the vector's cells' left values and steps are loaded once and spread to their pixels
// by a lane lookup, the pixels cast or sampled are kept by a blend.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "render/cpu/CellRowInterpolation.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cstdint>

#include "render/cpu/CellRowInterpolation.hpp"

HWY_BEFORE_NAMESPACE();
namespace slabcast::render::cpu {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void InterpolateCellRowImpl(const float* left, const float* step, const std::uint8_t* flags, int width,
                            int scale, bool sampleRow, int bits, std::uint16_t* pixels) {
    const float countScale = bits == 16 ? 65535.0f : 255.0f;
    // The scalar form, for the row's tail (and the whole row where a vector holds no whole cells);
    // the vectors below compute the same expression (their MulAdd unfused where the target has no
    // FMA, so a pixel may round a count apart: interpolated pixels need only lie within their cell).
    const auto one = [&](int x) {
        const int i = x / scale, k = x - i * scale;
        if (flags[x] != 0 || (sampleRow && k == 0)) {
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
        for (; x + lanes <= width; x += lanes) {
            const int i = x / scale;
            const auto l = hn::TableLookupLanes(hn::LoadU(df, left + i), cellOfLane);
            const auto s = hn::TableLookupLanes(hn::LoadU(df, step + i), cellOfLane);
            const auto g = hn::Min(hn::Max(hn::MulAdd(kf, s, l), zero), unit);
            const auto counts = hn::ConvertTo(di, hn::MulAdd(g, countV, half));
            auto keep = hn::RebindMask(df, hn::Ne(hn::PromoteTo(di, hn::LoadU(d8, flags + x)), hn::Zero(di)));
            if (sampleRow) {
                keep = hn::Or(keep, sample);
            }
            const auto old = hn::PromoteTo(di, hn::LoadU(d16, pixels + x));
            const auto merged = hn::IfThenElse(hn::RebindMask(di, keep), old, counts);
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
                        bool sampleRow, int bits, std::uint16_t* pixels) {
    HWY_DYNAMIC_DISPATCH(InterpolateCellRowImpl)(left, step, flags, width, scale, sampleRow, bits, pixels);
}

}  // namespace slabcast::render::cpu
#endif
