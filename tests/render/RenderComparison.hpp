#pragma once
// What the render tests share: comparing two images count by count (and two HU projections bit
// for bit), the small structured volume
// and the base view the comparisons use, and the float64 reference's pair of a view.
//
// Tolerance: a renderer evaluates the geometry in float32 and filters its own way (GL with the
// texture unit, float weights on llvmpipe, or the manual filter; the CPU renderer in SIMD float), so
// a display value can differ from the reference by a little and land on the other side of a
// rounding boundary (1 count). And a sample within float precision of a face of the box can be in
// for one renderer and out for the other; for a ray that grazes the box with one or two samples that
// can change the pixel by any amount (the accuracy bench finds one such pixel in ~500k at rotated
// views of thin volumes). So: at least 99.9% of pixels within one count (at 16 bits: within 257, one
// 8-bit count, the same physical accuracy), and no bound on the rare rest beyond that share.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "TestVolumes.hpp"
#include "render/ReferenceRenderer.hpp"
#include "render/Renderer.hpp"
#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/View.hpp"

namespace slabcast::rendertest {

// The names the render tests speak in, for the files that say `using namespace slabcast::rendertest`.
using payload::StereoPair;
using proto::ProjectionMode;
using proto::View;
using render::RenderOptions;
using render::RenderStats;

constexpr double MAX_SHARE_OVER_ONE_COUNT = 0.001;

struct Difference {
    int maxCounts = 0;
    double shareOverOne = 0;  // of pixels off by more than one (8-bit) count
};

// Whether two HU projections are the same floats: bytes, not values, so that a -0 for a 0 or
// another NaN differs. (An empty projection has no data() to compare: memcmp of null is undefined,
// and UBSan says so.)
inline bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() &&
           (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

inline Difference compare(const payload::GreyImage& a, const payload::GreyImage& b) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.pixels.size(), b.pixels.size());
    const int oneCount = a.bits == 16 ? 257 : 1;
    Difference d;
    std::size_t over = 0;
    for (std::size_t i = 0; i < std::min(a.pixels.size(), b.pixels.size()); ++i) {
        const int diff = std::abs(int(a.pixels[i]) - int(b.pixels[i]));
        d.maxCounts = std::max(d.maxCounts, diff);
        over += diff > oneCount ? 1 : 0;
    }
    d.shareOverOne = a.pixels.empty() ? 0 : double(over) / double(a.pixels.size());
    return d;
}

inline proto::View baseView() {
    proto::View v = proto::View::defaults();
    v.image.width = 64;
    v.image.height = 48;
    v.window = {0, 1200};
    v.slab.thicknessMm = 20;
    v.slab.samplesPerSlice = 3;
    return v;
}

inline std::shared_ptr<const volume::Volume> structuredVolume() {
    // Smooth structure plus noise: every sample position matters, as in CT.
    auto v = testvol::randomVolume({24, 20, 12}, {0.9, 1.1, 2.5}, -40, 40, 7);
    for (int k = 0; k < v->dims.z; ++k) {
        for (int j = 0; j < v->dims.y; ++j) {
            for (int i = 0; i < v->dims.x; ++i) {
                const double r = std::hypot(i - 11.5, j - 9.5, (k - 5.5) * 2.5);
                v->hu[v->index(i, j, k)] += static_cast<int16_t>(r < 6 ? 900 - 100 * r : -800 + 20 * r);
            }
        }
    }
    return v;
}

inline payload::StereoPair renderReference(const std::shared_ptr<const volume::Volume>& vol,
                                           const proto::View& v) {
    render::ReferenceRenderer r(2);
    auto id = r.addVolume(vol);
    EXPECT_TRUE(id);
    auto pair = r.render(*id, v, {});
    EXPECT_TRUE(pair) << (pair ? "" : pair.error().message);
    return pair ? std::move(pair).value() : payload::StereoPair{};
}

}  // namespace slabcast::rendertest
