// The float64 reference renderer against expectations derived by hand from proto/GEOMETRY.md:
// stereo disparity, monoscopic views, the N = 1 slice, full turns, and the three projection modes on
// volumes whose trilinear values are known exactly (linear ramps).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "TestVolumes.hpp"
#include "render/ReferenceRenderer.hpp"

using namespace slabcast;
using proto::View;

namespace {

payload::StereoPair renderOrDie(render::Renderer& r, const std::shared_ptr<const volume::Volume>& vol,
                                const View& v, render::RenderStats* stats = nullptr) {
    auto id = r.addVolume(vol);
    EXPECT_TRUE(id);
    auto pair = r.render(*id, v, {}, stats);
    EXPECT_TRUE(pair) << (pair ? "" : pair.error().message);
    return std::move(pair).value();
}

// Mean column of the pixels brighter than half scale.
double brightCentroidU(const payload::GreyImage& img) {
    double sum = 0, count = 0;
    for (int v = 0; v < img.height; ++v) {
        for (int u = 0; u < img.width; ++u) {
            if (img.at(u, v) > 127) {
                sum += u;
                count += 1;
            }
        }
    }
    EXPECT_GT(count, 0);
    return sum / count;
}

View smallView(int w, int h) {
    View v = View::defaults();
    v.image.width = w;
    v.image.height = h;
    v.window = {0, 1000};
    return v;
}

}  // namespace

// A point in front of the zero-parallax plane (nearer the eyes) appears further right to the left eye
// than to the right eye (crossed disparity); behind it, the other way (uncrossed); on it, no disparity.
TEST(ReferenceRenderer, DisparityIsCrossedInFrontAndUncrossedBehind) {
    render::ReferenceRenderer r;
    View v = smallView(96, 96);
    v.slab.thicknessMm = 64;
    v.stereo = {3, 200};
    struct Case {
        int k;         // blob slice; volume z = k + 0.5 - 32 mm
        int expected;  // sign of (left - right) centroid
    };
    for (Case c : {Case{12, +1}, Case{52, -1}, Case{32, 0}}) {
        auto vol = testvol::blobVolume({64, 64, 64}, {1, 1, 1}, {32, 32, c.k}, 2);
        const auto pair = renderOrDie(r, vol, v);
        const double d = brightCentroidU(pair.left) - brightCentroidU(pair.right);
        if (c.expected == 0) {
            EXPECT_NEAR(d, 0, 0.6) << "slice " << c.k;
        } else {
            EXPECT_GT(d * c.expected, 1.0) << "slice " << c.k << " disparity " << d;
        }
    }
}

TEST(ReferenceRenderer, ParallaxZeroGivesIdenticalEyesFromOneCast) {
    render::ReferenceRenderer r;
    View v = smallView(40, 30);
    v.stereo.parallaxDeg = 0;
    v.slab.thicknessMm = 12;
    v.rotation = {25, -40};
    render::RenderStats stats;
    const auto pair = renderOrDie(r, testvol::randomVolume({20, 16, 10}, {0.8, 1.1, 2}), v, &stats);
    EXPECT_EQ(stats.eyesCast, 1);
    EXPECT_EQ(pair.left.pixels, pair.right.pixels);
}

// With one plane and no rotation, every ray crosses the plane at its own screen point (the screen is
// the plane through the slab centre), so the image is the axial slice at z = c resampled at the
// screen points, whatever the eyes and the distance. On a linear ramp the trilinear value is the ramp
// evaluated at the clamped continuous index, so the expectation needs no interpolation code.
TEST(ReferenceRenderer, OnePlaneEqualsTheResampledSlice) {
    const glm::ivec3 dims{20, 16, 10};
    const glm::dvec3 sp{0.8, 1.1, 2.0};
    auto vol = testvol::uniformVolume(dims, sp, 0);
    auto ramp = [](double i, double j, double k) { return 7 * i - 5 * j + 11 * k; };
    for (int k = 0; k < dims.z; ++k) {
        for (int j = 0; j < dims.y; ++j) {
            for (int i = 0; i < dims.x; ++i) {
                vol->hu[vol->index(i, j, k)] = static_cast<int16_t>(ramp(i, j, k));
            }
        }
    }
    render::ReferenceRenderer r;
    View v = smallView(37, 29);
    v.image.bits = 16;
    v.window = {40, 400};
    v.slab.centerMm = 3.3;
    v.slab.thicknessMm = 2.0;
    v.slab.samplesPerSlice = 1;  // N = 1
    v.zoom = 1.3;
    v.panMm = {1.7, -2.1};
    v.stereo = {4, 150};
    const auto pair = renderOrDie(r, vol, v);

    const double fx = std::max(dims.x * sp.x, dims.y * sp.y) / v.zoom;
    const double fy = fx * v.image.height / v.image.width;
    int checked = 0;
    for (int pv = 0; pv < v.image.height; ++pv) {
        for (int pu = 0; pu < v.image.width; ++pu) {
            const double x = (pu + 0.5) / v.image.width * fx - fx / 2 + v.panMm[0];
            const double y = (pv + 0.5) / v.image.height * fy - fy / 2 + v.panMm[1];
            int expected = 0;
            if (std::abs(x) <= dims.x * sp.x / 2 && std::abs(y) <= dims.y * sp.y / 2) {
                auto idx = [](double p, double s, int n) {
                    return std::clamp(p / s + n / 2.0 - 0.5, 0.0, n - 1.0);
                };
                const double hu = ramp(idx(x, sp.x, dims.x), idx(y, sp.y, dims.y), idx(3.3, sp.z, dims.z));
                expected = static_cast<int>(std::lround(std::clamp((hu - 40) / 400 + 0.5, 0.0, 1.0) * 65535));
                ++checked;
            }
            // Exact up to float64 rounding of the ray crossing: one 16-bit count.
            ASSERT_NEAR(pair.left.at(pu, pv), expected, 1) << pu << "," << pv;
            ASSERT_NEAR(pair.right.at(pu, pv), expected, 1) << pu << "," << pv;
        }
    }
    EXPECT_GT(checked, 500);
}

TEST(ReferenceRenderer, FullTurnsChangeNothing) {
    render::ReferenceRenderer r;
    auto vol = testvol::randomVolume({18, 14, 9}, {1, 1.2, 2.5});
    View v = smallView(31, 23);
    v.slab.thicknessMm = 10;
    v.rotation = {15, 25};
    const auto base = renderOrDie(r, vol, v);
    v.rotation = {15 + 360, 25 - 720};
    EXPECT_EQ(renderOrDie(r, vol, v).left.pixels, base.left.pixels);
    v.rotation = {15 - 1e6 * 360, 25 + 3600};
    EXPECT_EQ(renderOrDie(r, vol, v).right.pixels, base.right.pixels);
}

// One centred pixel looks straight down z through a volume whose slices are constant (hu = 100 k), so
// each plane's sample is the ramp at its z and the three modes can be computed in closed form.
TEST(ReferenceRenderer, ModesAndDepthWeightsOnAnAxialRamp) {
    const glm::ivec3 dims{3, 3, 12};
    auto vol = testvol::uniformVolume(dims, {1, 1, 2}, 0);
    for (int k = 0; k < dims.z; ++k) {
        for (int j = 0; j < 3; ++j) {
            for (int i = 0; i < 3; ++i) {
                vol->hu[vol->index(i, j, k)] = static_cast<int16_t>(100 * k);
            }
        }
    }
    auto huAt = [](double z) { return 100 * std::clamp(z / 2 + 6 - 0.5, 0.0, 11.0); };
    render::ReferenceRenderer r;
    View v = smallView(1, 1);
    v.image.bits = 16;
    v.window = {600, 2000};
    v.slab.thicknessMm = 10;
    v.slab.centerMm = 1;
    v.slab.samplesPerSlice = 2.5;  // N = round(12.5) = 13: halves round away from zero
    v.depthFalloffPerMm = 0.07;
    const proto::SlabPlanes planes = proto::slabPlanes(v, vol->shape());
    const int n = planes.count;
    ASSERT_EQ(n, 13);

    double maxW = 0, minG = 1, sumWV = 0, sumW = 0;
    for (int p = 0; p < n; ++p) {
        const double z = 1 - 5 + (p + 0.5) * 10.0 / n;
        const double g = std::clamp((huAt(z) - 600) / 2000 + 0.5, 0.0, 1.0);
        const double w = std::exp(-0.07 * (p + 0.5) * 10.0 / n);
        maxW = std::max(maxW, w * g);
        minG = std::min(minG, g);
        sumWV += w * huAt(z);
        sumW += w;
    }
    auto q = [](double g) { return static_cast<int>(std::lround(g * 65535)); };
    v.mode = proto::ProjectionMode::Mip;
    EXPECT_NEAR(renderOrDie(r, vol, v).left.at(0, 0), q(maxW), 1);
    v.mode = proto::ProjectionMode::MinIp;
    EXPECT_NEAR(renderOrDie(r, vol, v).left.at(0, 0), q(minG), 1);
    v.mode = proto::ProjectionMode::Mean;
    EXPECT_NEAR(renderOrDie(r, vol, v).left.at(0, 0),
                q(std::clamp((sumWV / sumW - 600) / 2000 + 0.5, 0.0, 1.0)), 1);
}
