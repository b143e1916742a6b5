#pragma once
// The image side of a refined render (RenderOptions::refineScale, refineCounts), between the
// CpuRenderer's two casts: after the coarse grid is cast, which pixels need an exact cast, and,
// after that cast, the bilinear interpolation of the others. Pure functions on rows of one eye, so
// that bands of rows run on the arena's threads at once.
//
// The coarse grid of scale s holds the view's pixels (s i, s j), ceil(width / s) x ceil(height / s)
// of them. A pixel that is not one belongs to the cell of samples (i, j), (i + 1, j), (i, j + 1),
// (i + 1, j + 1), i = x / s, j = y / s, clamped at the image's last sample. The decision is made on
// display values (after the window, in [0, 1]), so the threshold is in counts a reader sees.
//
// One level, not a hierarchy. Refining scale 4 through the grid of scale 2 (cast a spread cell's
// scale-2 points, then only the scale-2 cells that spread in turn) was built and measured on the
// 512x512 phantom, 12 mip views: it casts 17 % fewer rays (s4r8: 0.256 of the pixels against 0.309,
// at 43.8 against 44.4 dB) but is slower (1.19x the accurate pair's speed against 1.51x), because a
// packed cast costs more a ray the more its lanes scatter. Measured per ray at N = 45 (lung window,
// median of 21): a dense cast 30 ns straight and 41 rotated; a single level's packed casts (runs of
// 4 pixels) 38 straight and 62 to 83 rotated; the hierarchy's (runs of 2, and the scale-2 grid) 63
// to 70 straight. Cheaper scattered casts would have to come first. The s4 coarse grid alone
// (s4r255) costs 0.14 of the accurate pair straight and 0.16 rotated, not 1/16: rays 4 voxels apart
// share no cache lines and, rotated, no footprint scratch (a packed chunk reading a scratch of its
// lanes' box was tried as well: within the noise, 0 to 5 %). Packing the flagged pixels in 4x4
// tiles instead of rows, so that a chunk's 64 lanes were a few neighbouring cells whose exact
// per-plane box (from the lanes' own cells) could feed a scratch, was slower again: s4r8 rotated
// 1.24x the accurate pair's speed against 1.55x at N = 9, 1.32x against 1.49x at N = 45 (mip, one
// binary, tiles then rows in back-to-back bench runs). The flagged cells of a tile row lie apart,
// so few chunks' boxes were compact, and working out a box per chunk and plane cost what the
// samples saved.
//
// The flagging is near the best a rule on cells can do; the costs are what stop it. Measured on the
// accurate renders themselves (left eyes of the bench's 12 mip views, the s4 grid taken from their
// own pixels, so each cell's interpolation error is known, and cells cast in order of their mean
// squared error): 40 dB needs 0.14 of the pixels cast (0.125: 38.7 dB, 0.15: 41.2 dB); the spread
// rule casts 0.20 at 16 counts for 41.7 dB in the same computation. (Choosing single pixels, were
// that possible, would need 0.10 for 40.6 dB.) With 0.14 of the rays at a dense ray's cost and the
// grid at its 1/16 share, s4r16 would run at 4 to 5 times the accurate pair; it runs at 2.0 (mip,
// 41.9 dB), because the grid costs 0.18 of the pair (mip at N = 45 straight; every coarse row builds
// its planes' whole rows for a quarter of their pixels) and a flagged ray 1.85 dense ones (22
// against 12 ns there: a packed row too builds whole plane rows, for its 0.23 of the pixels, and
// the build is 0.6 of its cost). Building a packed row's planes only over the 16-voxel blocks its
// lanes read (0.63 of them) was tried: marking the blocks on every pass cost more than the build
// saved (s4r16 at 5.0 to 5.1 ms against 4.1 to 4.3, one probe, the two binaries alternated).
//
// What was cut since (one probe of CpuRenderer renders, mip, mediastinum window, median of 201;
// the setting's time before and after): the image side windowed every pixel and then overwrote
// three quarters of them (now interpolateCellRow windows only the kept ones), packed the flagged
// columns one at a time, decided the cells in a loop that did not vectorize (s4r16 N = 9 straight
// 1.13 -> 0.975 ms, rotated 1.50 -> 1.36); a sparse row built its plane rows over the whole row
// (now between its first and last lanes' crossings) and walked every vector of the row, and a
// packed row's last vector took its empty lanes (voxel 0) into its window, which put it on gathers
// (s4r14k N = 45 straight 1.71 -> 1.53 ms). With knots where the rays do not drift
// (RenderOptions::sliceKnotsMaxDriftVoxels) the straight views' refined casts sample 16 slices
// instead of 45 planes, and s4r14k is at 3x the accurate pair in the quality table.
// Tried and not kept: sparse rows sampling their cells straight from the voxel rows, by gathers
// (s4r16 N = 45 straight 3.7 -> 6.8 ms) or by 16-bit permutations of voxel-row registers
// (vpermw, vpermi2w; s4r14k 1.53 -> 2.52 ms); the rotated grid reading a footprint scratch, with
// chunks of 16 to 64 coarse columns (0.40 -> 0.66 to 0.77 ms); a y-paired copy of the volume, so
// that a rotated sparse sample gathers half the elements (64-bit 2x2 cells: within 0 to 5 %, the
// gathers' latency, not their width, is what a sparse rotated cast waits on); the simple
// partitioner; passes of 12 planes (N = 9 rotated 4 % faster, N = 45 13 % slower).

#include <cstdint>
#include <span>

#include "slabcast/proto/View.hpp"

namespace slabcast::render::cpu {

struct CoarseGrid {
    int scale = 1;
    int width = 0, height = 0;  // the view's image
    int coarseWidth() const { return (width + scale - 1) / scale; }
    int coarseHeight() const { return (height + scale - 1) / scale; }
};

// g[i]: the display value in [0, 1] of a cast value, windowMap's float arithmetic before its rounding
// (projection in HU), or the value itself (display: a WeightedMaxDisplay cast).
void displayValues(std::span<const float> cast, const proto::View::Window& window, bool display,
                   std::span<float> g);

// For the view's rows [v0, v1) of one eye: flags (mask, width x height) the pixels to cast exactly
// (not a coarse sample, and their cell's display values spread over more than thresholdCounts/255)
// and clears the others'; copies the coarse samples' cast values into their pixels of `full` (the
// view's projection). Returns how many pixels it flagged.
int markExactCasts(const CoarseGrid& grid, const float* coarseCast, const float* coarseDisplay,
                   int thresholdCounts, int v0, int v1, std::uint8_t* mask, float* full);

// Rows [v0, v1) of the eye's image (out, 8 or 16 bits): every pixel that is neither a coarse sample
// nor flagged in mask becomes its cell's bilinear interpolation of coarseDisplay, rounded as
// windowMap rounds; the others the window of their value in `full` (the view's projection, as
// markExactCasts and the exact casts filled it), exactly as windowMap (or, display: quantizing)
// gives it.
void interpolateCells(const CoarseGrid& grid, const float* coarseDisplay, const std::uint8_t* mask,
                      const float* full, bool display, const proto::View::Window& window, int bits, int v0,
                      int v1, std::uint16_t* out);

}  // namespace slabcast::render::cpu
