#pragma once
// Slice knots (RenderOptions::slicePlanes, the quality setting's "k"): a cheaper plan for the same
// slab. Plane m's sample is the z interpolation (1 - w) V_k + w V_k+1 of the two slices around it,
// so along a ray that does not drift in x and y between two slices every plane of the gap is a
// point on the line between the slices' values. The plan then needs each slice once, not each
// plane:
// - mip: over a gap the line's largest value is at one of the gap's outermost planes (least and
//   greatest w), so the max over the gap's planes is max(lerp(a, b, wLo), lerp(a, b, wHi)) from the
//   two slices' samples a and b. minip likewise with min.
// - mean (with or without falloff): sum_m weight_m v_m = sum_k c_k V_k, c_k the slice's share of the
//   planes' weights, worked out once per render.
// At samples_per_slice 3 that is 16 samples a ray instead of 45, each reading one slice instead of
// two. What it gives up is the drift: a ray that crosses the gap obliquely meets each plane at
// another (x, y), and the knots sample only the slices' crossings. Straight views drift by the
// perspective's few hundredths of a voxel a gap; rotated ones by voxels (measured in the quality
// bench, where a rotated view is 35 degrees off axis).

#include "render/cpu/CastPlan.hpp"

namespace slabcast::render::cpu {

// Turns a plan of the slab's planes into its slice-knot plan, in place, and returns true; or leaves
// it as it is and returns false where knots do not apply (mip with falloff, whose display weights
// are per plane; a falloff so steep that the slab's weights underflow) or save nothing (no more
// planes than slices). sliceSpacingMm: the volume's slice spacing.
bool toSliceKnots(CastPlan& plan, double sliceSpacingMm);

// How far (voxels of x or y, the larger) the plan's rays move sideways between two slices, at most:
// the knots' error grows with it. Over every pixel of both eyes, from the corner pixels' rays (the
// sideways slope d.x / d.z of a pixel's ray is a ratio of affine functions of (u, v), monotone along
// each row and column where d.z keeps its sign, so its extremes are at the corners); infinity where
// some ray runs parallel to the slices or the rays run both ways in z.
double sliceDriftVoxels(const CastPlan& plan, double sliceSpacingMm);

}  // namespace slabcast::render::cpu
