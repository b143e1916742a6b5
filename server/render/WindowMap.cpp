#include "render/WindowMap.hpp"

#include <algorithm>
#include <cassert>

namespace slabcast::render {

void windowMap(std::span<const float> hu, const proto::View::Window& window, int bits,
               std::span<uint16_t> out) {
    assert(hu.size() == out.size());
    // The shader's uniforms: level, 1 / width and the scale, rounded to float as glUniform does.
    const float level = static_cast<float>(window.level);
    const float invWidth = static_cast<float>(1.0 / window.width);
    const float scale = bits == 16 ? 65535.0f : 255.0f;
    const std::size_t n = std::min(hu.size(), out.size());
    const float* __restrict in = hu.data();
    uint16_t* __restrict o = out.data();
    // g is clamped to [0, 1], so g * scale + 0.5 is in [0.5, scale + 0.5], where truncation is floor.
    // NO_SAMPLE (below -1e29, as in the shader) gets scale 0, hence count 0. Written as selects of
    // std::max, std::min and the scale so that GCC if-converts and vectorizes the loop (std::clamp's
    // branches stop it; oddly, so does dropping the scale select); CMakeLists.txt also asks for the
    // dynamic cost model for this file, since -O2's "very cheap" one declines the loop.
    for (std::size_t i = 0; i < n; ++i) {
        const float v = in[i];
        float g = (v - level) * invWidth + 0.5f;
        g = std::max(0.0f, g);  // this order maps NaN to 0, as the reference does
        g = std::min(g, 1.0f);
        const float s = v > -1.0e29f ? scale : 0.0f;
        o[i] = static_cast<uint16_t>(static_cast<int>(g * s + 0.5f));
    }
}

}  // namespace slabcast::render
