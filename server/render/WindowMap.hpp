#pragma once
// Window/level on the CPU: maps a projection in HU to display counts, the same float32 arithmetic as
// shaders/window_level.frag, so a cached projection can be re-windowed without a GPU round trip.
//
// Why on the CPU: a window/level drag changes nothing but two numbers, and on Mesa's llvmpipe the GL
// window pass (draw, rasterizer threads, readback) costs about 1.2 ms an eye at 512x512, against about
// 0.1 ms for this loop, which the compiler vectorizes. On a GPU the pass itself is cheap but the
// readback is not, so the mirror pays there as well. The later SIMD CPU renderer windows its
// projections with the same function.

#include <cstdint>
#include <span>

#include "slabcast/proto/View.hpp"

namespace slabcast::render {

// What a cast writes for a pixel whose ray met no sample (slab_project.frag's NO_SAMPLE); it maps to 0.
inline constexpr float PROJECTION_NO_SAMPLE = -1.0e30f;

// out[i] = the display count of hu[i] for the window, in [0, 2^bits - 1] (bits 8 or 16). Sizes match.
void windowMap(std::span<const float> hu, const proto::View::Window& window, int bits,
               std::span<uint16_t> out);

}  // namespace slabcast::render
