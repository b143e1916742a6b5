#include "render/cpu/Refinement.hpp"

#include <algorithm>
#include <cassert>
#include <cstddef>

namespace slabcast::render::cpu {

void displayValues(std::span<const float> cast, const proto::View::Window& window, bool display,
                   std::span<float> g) {
    assert(cast.size() == g.size());
    if (display) {
        std::copy(cast.begin(), cast.end(), g.begin());
        return;
    }
    // windowMap's arithmetic (WindowMap.cpp): the same float level and 1 / width, the same clamps;
    // no sample is 0.
    const float level = static_cast<float>(window.level);
    const float invWidth = static_cast<float>(1.0 / window.width);
    for (std::size_t i = 0; i < g.size(); ++i) {
        const float v = cast[i];
        float d = (v - level) * invWidth + 0.5f;
        d = std::max(0.0f, d);
        d = std::min(d, 1.0f);
        g[i] = v > -1.0e29f ? d : 0.0f;
    }
}

int markExactCasts(const CoarseGrid& grid, const float* coarseCast, const float* coarseDisplay,
                   int thresholdCounts, int v0, int v1, std::uint8_t* mask, float* full) {
    const int s = grid.scale, w = grid.width;
    const int cw = grid.coarseWidth(), ch = grid.coarseHeight();
    // In display units; a spread exactly at the threshold is interpolated.
    const float threshold = static_cast<float>(thresholdCounts) / 255.0f;
    int flagged = 0;
    for (int y = v0; y < v1; ++y) {
        const int j = y / s;
        const int j1 = std::min(j + 1, ch - 1);
        const float* row0 = coarseDisplay + static_cast<std::size_t>(j) * cw;
        const float* row1 = coarseDisplay + static_cast<std::size_t>(j1) * cw;
        std::uint8_t* flags = mask + static_cast<std::size_t>(y) * w;
        const bool sampleRow = y % s == 0;
        for (int i = 0; i < cw; ++i) {
            const int i1 = std::min(i + 1, cw - 1);
            const float lo = std::min(std::min(row0[i], row0[i1]), std::min(row1[i], row1[i1]));
            const float hi = std::max(std::max(row0[i], row0[i1]), std::max(row1[i], row1[i1]));
            const std::uint8_t exact = hi - lo > threshold ? 1 : 0;
            const int x0 = i * s, x1 = std::min(x0 + s, w);
            for (int x = x0; x < x1; ++x) {
                flags[x] = exact;
            }
            if (sampleRow) {
                flags[x0] = 0;  // cast already
                full[static_cast<std::size_t>(y) * w + x0] = coarseCast[static_cast<std::size_t>(j) * cw + i];
            }
            flagged += exact * (x1 - x0 - (sampleRow ? 1 : 0));
        }
    }
    return flagged;
}

void interpolateCells(const CoarseGrid& grid, const float* coarseDisplay, const std::uint8_t* mask, int bits,
                      int v0, int v1, std::uint16_t* out) {
    const int s = grid.scale, w = grid.width;
    const int cw = grid.coarseWidth(), ch = grid.coarseHeight();
    const float scale = bits == 16 ? 65535.0f : 255.0f;
    const float invS = 1.0f / static_cast<float>(s);
    for (int y = v0; y < v1; ++y) {
        const int j = y / s;
        const int j1 = std::min(j + 1, ch - 1);
        const float fy = static_cast<float>(y - j * s) * invS;
        const float* row0 = coarseDisplay + static_cast<std::size_t>(j) * cw;
        const float* row1 = coarseDisplay + static_cast<std::size_t>(j1) * cw;
        const std::uint8_t* flags = mask + static_cast<std::size_t>(y) * w;
        std::uint16_t* pixels = out + static_cast<std::size_t>(y) * w;
        const bool sampleRow = y % s == 0;
        for (int i = 0; i < cw; ++i) {
            const int x0 = i * s, x1 = std::min(x0 + s, w);
            if (flags[std::min(x0 + 1, x1 - 1)] != 0) {
                continue;  // the cell is cast exactly (its flags are all alike but the sample's)
            }
            const int i1 = std::min(i + 1, cw - 1);
            const float top0 = row0[i], top1 = row0[i1], bottom0 = row1[i], bottom1 = row1[i1];
            for (int x = sampleRow ? x0 + 1 : x0; x < x1; ++x) {
                const float fx = static_cast<float>(x - x0) * invS;
                const float top = top0 + fx * (top1 - top0);
                const float bottom = bottom0 + fx * (bottom1 - bottom0);
                const float g = std::clamp(top + fy * (bottom - top), 0.0f, 1.0f);
                pixels[x] = static_cast<std::uint16_t>(static_cast<int>(g * scale + 0.5f));
            }
        }
    }
}

}  // namespace slabcast::render::cpu
