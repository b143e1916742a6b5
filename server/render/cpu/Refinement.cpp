#include "render/cpu/Refinement.hpp"

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <cstring>
#include <vector>

#include "render/cpu/CellRowInterpolation.hpp"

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
    // The s rows of a cell row share their flags: decided once a cell row into a row of pixels
    // (rowFlags), then copied; measured 5.6 % of a coarse-only s4 render when every pixel row
    // decided its cells again.
    thread_local std::vector<std::uint8_t> rowFlags, cellFlags;
    rowFlags.resize(static_cast<std::size_t>(w));
    cellFlags.resize(static_cast<std::size_t>(cw));
    int decided = -1, perRow = 0, perSampleRow = 0;
    int flagged = 0;
    for (int y = v0; y < v1; ++y) {
        const int j = y / s;
        if (j != decided) {
            decided = j;
            const int j1 = std::min(j + 1, ch - 1);
            const float* row0 = coarseDisplay + static_cast<std::size_t>(j) * cw;
            const float* row1 = coarseDisplay + static_cast<std::size_t>(j1) * cw;
            // The cells' decisions first, in a loop of their own that the compiler vectorizes (the
            // last cell, whose right neighbour is itself, after it); then spread to their pixels.
            // One loop doing both, with a fill a cell, was 0.065 of a refined N = 9 pair.
            std::uint8_t* exact = cellFlags.data();
            for (int i = 0; i + 1 < cw; ++i) {
                const float lo = std::min(std::min(row0[i], row0[i + 1]), std::min(row1[i], row1[i + 1]));
                const float hi = std::max(std::max(row0[i], row0[i + 1]), std::max(row1[i], row1[i + 1]));
                exact[i] = hi - lo > threshold ? 1 : 0;
            }
            {
                const int i = cw - 1;
                exact[i] = std::max(row0[i], row1[i]) - std::min(row0[i], row1[i]) > threshold ? 1 : 0;
            }
            int cells = 0;
            for (int i = 0; i < cw; ++i) {
                cells += exact[i];
            }
            std::uint8_t* flags = rowFlags.data();
            const int whole = w / s;  // cells of s pixels; the last may be narrower
            // A cell's s flags as one 2- or 4-byte word (a byte loop of s did not vectorize).
            if (s == 4) {
                for (int i = 0; i < whole; ++i) {
                    const std::uint32_t word = exact[i] * 0x01010101u;
                    std::memcpy(flags + 4 * i, &word, 4);
                }
            } else if (s == 2) {
                for (int i = 0; i < whole; ++i) {
                    const std::uint16_t word = static_cast<std::uint16_t>(exact[i] * 0x0101u);
                    std::memcpy(flags + 2 * i, &word, 2);
                }
            } else {
                for (int i = 0; i < whole; ++i) {
                    std::fill(flags + i * s, flags + (i + 1) * s, exact[i]);
                }
            }
            for (int x = whole * s; x < w; ++x) {
                flags[x] = exact[whole];
            }
            const int lastWidth = w - (cw - 1) * s;  // the last cell's pixels
            perRow = (cells - exact[cw - 1]) * s + exact[cw - 1] * lastWidth;
            perSampleRow = perRow - cells;
        }
        std::uint8_t* flags = mask + static_cast<std::size_t>(y) * w;
        std::copy(rowFlags.begin(), rowFlags.end(), flags);
        if (y % s == 0) {
            // The coarse samples: cast already.
            const float* cast = coarseCast + static_cast<std::size_t>(j) * cw;
            float* row = full + static_cast<std::size_t>(y) * w;
            for (int i = 0; i < cw; ++i) {
                flags[i * s] = 0;
                row[i * s] = cast[i];
            }
            flagged += perSampleRow;
        } else {
            flagged += perRow;
        }
    }
    return flagged;
}

void interpolateCells(const CoarseGrid& grid, const float* coarseDisplay, const std::uint8_t* mask,
                      const float* full, bool display, const proto::View::Window& window, int bits, int v0,
                      int v1, std::uint16_t* out) {
    const int s = grid.scale, w = grid.width;
    const int cw = grid.coarseWidth(), ch = grid.coarseHeight();
    const float invS = 1.0f / static_cast<float>(s);
    // Each row interpolates the coarse rows in y first, once a cell (a loop the compiler vectorizes),
    // then each cell's pixels in x from those values and the cell's step (interpolateCellRow):
    // measured 12.9 % of a coarse-only s4 render when every pixel interpolated in x twice and then
    // in y, and 9 % of an s4r16k one with a scalar loop over the pixels.
    thread_local std::vector<float> column, step;
    column.assign(static_cast<std::size_t>(cw + CELL_ROW_PADDING), 0.0f);
    step.assign(static_cast<std::size_t>(cw + CELL_ROW_PADDING), 0.0f);
    for (int y = v0; y < v1; ++y) {
        const int j = y / s;
        const int j1 = std::min(j + 1, ch - 1);
        const float fy = static_cast<float>(y - j * s) * invS;
        const float* row0 = coarseDisplay + static_cast<std::size_t>(j) * cw;
        const float* row1 = coarseDisplay + static_cast<std::size_t>(j1) * cw;
        float* col = column.data();
        for (int i = 0; i < cw; ++i) {
            col[i] = row0[i] + fy * (row1[i] - row0[i]);
        }
        float* st = step.data();
        for (int i = 0; i + 1 < cw; ++i) {
            st[i] = (col[i + 1] - col[i]) * invS;
        }
        st[cw - 1] = 0.0f;  // the last cell has no right neighbour: its samples' value
        const KeptPixels kept{full + static_cast<std::size_t>(y) * w, display, window};
        interpolateCellRow(col, st, mask + static_cast<std::size_t>(y) * w, w, s, y % s == 0, bits, kept,
                           out + static_cast<std::size_t>(y) * w);
    }
}

}  // namespace slabcast::render::cpu
