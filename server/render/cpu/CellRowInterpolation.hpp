#pragma once
// The inner loop of interpolateCells (Refinement.hpp): one row of a refined render's image, its
// cells' pixels that are neither cast nor coarse samples filled from per-cell values. Written with
// Google Highway and dispatched at run time like the ray-cast kernel: the per-pixel loop was a
// scalar clamp, round and store, 9 % of a knot-refined render's profile once the straight cast got
// cheap (commit 2ab985d).

#include <cstdint>

#include "slabcast/proto/View.hpp"

namespace slabcast::render::cpu {

// The pixels a row keeps (cast exactly, or coarse samples): windowed from the row's cast values
// with windowMap's float arithmetic (WindowMap.cpp, bit for bit), or for a display cast
// (WeightedMaxDisplay) rounded as quantizeDisplay rounds. Windowing them here, and only them, saved
// the whole-image window pass a refined render made before (0.07 of an s4r16 pair at N = 9).
struct KeptPixels {
    const float* cast = nullptr;  // the row's cast values (HU, or display values), width of them
    bool display = false;
    proto::View::Window window;  // for HU
};

// For x in [0, width): cell i = x / scale, k = x - i scale; pixel x becomes
// round(clamp(left[i] + k step[i], 0, 1) * (bits == 16 ? 65535 : 255)), or, where flags[x] != 0
// (cast exactly) or (sampleRow and k == 0) (a coarse sample, cast), kept.cast[x] windowed. left and
// step hold at least width / scale + 1 cells plus CELL_ROW_PADDING floats (read, never used). scale
// is 2 or 4.
constexpr int CELL_ROW_PADDING = 64;
void interpolateCellRow(const float* left, const float* step, const std::uint8_t* flags, int width, int scale,
                        bool sampleRow, int bits, const KeptPixels& kept, std::uint16_t* pixels);

}  // namespace slabcast::render::cpu
