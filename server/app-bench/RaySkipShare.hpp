#pragma once
// What a per-ray brick skip could skip at most: the share of a view's samples whose brick (16x16x8
// voxels, with the +1 neighbours its trilinear cell reads) cannot pass the ray's maximum so far
// (mip; minip: its minimum), walking each ray's planes as the float64 reference does. It bounds a
// GL shader's brick skip, which tests per fragment: llvmpipe runs fragments in SIMD groups that
// skip only where every lane may (as the CPU renderer's 16-lane vectors do), and a GPU in warps.

#include "slabcast/proto/View.hpp"
#include "volume/Volume.hpp"

namespace slabcast::bench {

struct RaySkipShare {
    double skippable = 0;  // of the samples
    long long samples = 0;
};

// Every `stride`-th pixel of each row and column of the left eye; mip or minip views.
RaySkipShare raySkipShare(const volume::Volume& volume, const proto::View& view, int stride);

}  // namespace slabcast::bench
