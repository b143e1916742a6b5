#include "render/cpu/TileExtremes.hpp"

#include <algorithm>
#include <cstddef>

namespace slabcast::render::cpu {

TileExtremes::TileExtremes(const int16_t* voxels, int nx, int ny, int nz)
    : mTilesX(((nx - 1) >> TILE_SHIFT) + 1), mTilesY(((ny - 1) >> TILE_SHIFT) + 1) {
    const std::size_t perSlice = static_cast<std::size_t>(mTilesX) * mTilesY;
    mLeast.assign(perSlice * nz, INT16_MAX);
    mGreatest.assign(perSlice * nz, INT16_MIN);
    for (int k = 0; k < nz; ++k) {
        for (int j = 0; j < ny; ++j) {
            const int16_t* row = voxels + (static_cast<std::size_t>(k) * ny + j) * nx;
            const std::size_t tileRow = perSlice * k + static_cast<std::size_t>(j >> TILE_SHIFT) * mTilesX;
            for (int t = 0; t < mTilesX; ++t) {
                const int i0 = t << TILE_SHIFT, i1 = std::min(nx, i0 + (1 << TILE_SHIFT));
                int16_t lo = mLeast[tileRow + t], hi = mGreatest[tileRow + t];
                for (int i = i0; i < i1; ++i) {
                    lo = std::min(lo, row[i]);
                    hi = std::max(hi, row[i]);
                }
                mLeast[tileRow + t] = lo;
                mGreatest[tileRow + t] = hi;
            }
        }
    }
}

double TileExtremes::hiddenShare(int k0, int k1, float bottom, float top) const {
    const std::size_t perSlice = static_cast<std::size_t>(mTilesX) * mTilesY;
    const std::size_t first = perSlice * static_cast<std::size_t>(k0);
    const std::size_t end = perSlice * static_cast<std::size_t>(k1 + 1);
    std::size_t hidden = 0;
    for (std::size_t t = first; t < end; ++t) {
        hidden += mGreatest[t] <= bottom || mLeast[t] >= top ? 1 : 0;
    }
    return end > first ? static_cast<double>(hidden) / static_cast<double>(end - first) : 0.0;
}

void TileExtremes::tileBounds(bool greatest, int tx0, int tx1, int ty0, int ty1, int k0, int k1, float margin,
                              float* out, bool foldRows) const {
    const std::vector<int16_t>& tiles = greatest ? mGreatest : mLeast;
    const int width = tx1 - tx0 + 1;
    // In runs of up to RUN tiles of a row, slice by slice, so that each is one contiguous (vectorised)
    // min or max.
    constexpr int RUN = 256;
    int16_t extreme[RUN];
    for (int t0 = 0; t0 < width; t0 += RUN) {
        const int n = std::min(width - t0, RUN);
        for (int ty = ty0; ty <= ty1; ++ty) {
            if (!foldRows || ty == ty0) {
                std::fill(extreme, extreme + n, greatest ? INT16_MIN : INT16_MAX);
            }
            for (int k = k0; k <= k1; ++k) {
                const int16_t* row =
                    &tiles[(static_cast<std::size_t>(k) * mTilesY + ty) * mTilesX + tx0 + t0];
                for (int t = 0; t < n; ++t) {
                    extreme[t] = greatest ? std::max(extreme[t], row[t]) : std::min(extreme[t], row[t]);
                }
            }
            if (!foldRows || ty == ty1) {
                float* o = out + static_cast<std::size_t>(foldRows ? 0 : ty - ty0) * width + t0;
                for (int t = 0; t < n; ++t) {
                    o[t] = static_cast<float>(extreme[t]) + (greatest ? margin : -margin);
                }
            }
        }
    }
}

}  // namespace slabcast::render::cpu
