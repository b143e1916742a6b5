// The extremes of every view field and volume shape, on the float64 reference: each renders a finite,
// documented result (stated in each test) or is refused with a clear message. The GL tests run the
// same cases against this oracle.
#include <gtest/gtest.h>

#include <cmath>

#include "TestVolumes.hpp"
#include "render/ReferenceRenderer.hpp"
#include "slabcast/proto/ViewCodec.hpp"

using namespace slabcast;
using proto::View;

namespace {

View tiny(int w = 9, int h = 7) {
    View v = View::defaults();
    v.image.width = w;
    v.image.height = h;
    v.stereo.parallaxDeg = 0;
    return v;
}

payload::StereoPair draw(const std::shared_ptr<const volume::Volume>& vol, const View& v) {
    render::ReferenceRenderer r;
    auto id = r.addVolume(vol);
    EXPECT_TRUE(id);
    auto pair = r.render(*id, v, {});
    EXPECT_TRUE(pair) << (pair ? "" : pair.error().message);
    return std::move(pair).value();
}

// The value of the centre pixel, which sees the volume for every case below.
int centre(const View& v, const std::shared_ptr<const volume::Volume>& vol) {
    const auto p = draw(vol, v);
    return p.left.at(v.image.width / 2, v.image.height / 2);
}

int maxValue(const payload::GreyImage& img) {
    int m = 0;
    for (auto p : img.pixels) {
        m = std::max<int>(m, p);
    }
    return m;
}

}  // namespace

TEST(ReferenceExtremes, NarrowAndWideWindowsAndFarLevels) {
    auto water = testvol::uniformVolume({4, 4, 4}, {1, 1, 1}, 40);
    View v = tiny();
    v.window = {40, 1e-3};
    EXPECT_EQ(centre(v, water), 128);  // exactly at the level: g = 0.5
    v.window = {41, 1e-3};
    EXPECT_EQ(centre(v, water), 0);  // a hard threshold
    v.window = {39, 1e-3};
    EXPECT_EQ(centre(v, water), 255);
    v.window = {40, 1e-6};  // the schema's smallest width
    EXPECT_EQ(centre(v, water), 128);
    v.window = {0, 1e5};
    EXPECT_EQ(centre(v, water), 128);  // 0.5 + 40/1e5 -> 127.6 -> 128
    v.window = {1e4, 1500};
    EXPECT_EQ(centre(v, water), 0);
    v.window = {-1e4, 1500};
    EXPECT_EQ(centre(v, water), 255);
}

TEST(ReferenceExtremes, Int16LimitsOfHu) {
    View v = tiny();
    v.window = {0, 1e5};
    EXPECT_EQ(centre(v, testvol::uniformVolume({3, 3, 3}, {1, 1, 1}, -32768)), 44);  // 0.17232 * 255
    EXPECT_EQ(centre(v, testvol::uniformVolume({3, 3, 3}, {1, 1, 1}, 32767)), 211);  // 0.82767 * 255
    v.window = {-600, 1500};
    EXPECT_EQ(centre(v, testvol::uniformVolume({3, 3, 3}, {1, 1, 1}, -32768)), 0);
    EXPECT_EQ(centre(v, testvol::uniformVolume({3, 3, 3}, {1, 1, 1}, 32767)), 255);
}

TEST(ReferenceExtremes, SlabsThinThickAndOutside) {
    auto vol = testvol::randomVolume({8, 8, 10}, {1, 1, 2});
    View v = tiny();
    v.slab.thicknessMm = 1e-6;  // one plane
    EXPECT_GE(maxValue(draw(vol, v).left), 1);
    v.slab.thicknessMm = 1e5;  // 40x the volume: only the 15 000 planes inside are cast
    v.slab.samplesPerSlice = 0.3;
    const auto thick = draw(vol, v);
    EXPECT_GE(maxValue(thick.left), 1);
    v.slab = {-9.5, 1.0, 3};  // centred on the first slice's centre
    EXPECT_GE(maxValue(draw(vol, v).left), 1);
    v.slab = {-10, 0.5, 3};  // planes at the box face and beyond: the face still samples
    EXPECT_GE(maxValue(draw(vol, v).left), 1);
    v.slab = {10.5, 0.5, 3};  // wholly beyond the last slice: no sample anywhere, documented 0
    EXPECT_EQ(maxValue(draw(vol, v).left), 0);
    v.slab = {-1e5, 10, 3};
    EXPECT_EQ(maxValue(draw(vol, v).left), 0);
}

TEST(ReferenceExtremes, RotationsAtAndNearQuarterTurnsAndHuge) {
    auto vol = testvol::randomVolume({10, 9, 8}, {1, 1, 1.5});
    View v = tiny(15, 15);
    v.slab.thicknessMm = 6;
    v.stereo.parallaxDeg = 1;
    for (double deg : {89.999, 90.0, 180.0, -720.0, 1e6}) {
        v.rotation = {deg, 0};
        const auto a = draw(vol, v);
        v.rotation = {0, deg};
        const auto b = draw(vol, v);
        // At 90 degrees the planes are edge-on to the central rays: only oblique rays meet them, and
        // the image is dark in the middle but finite.
        EXPECT_LE(maxValue(a.left), 255) << deg;
        EXPECT_LE(maxValue(b.right), 255) << deg;
    }
    v.rotation = {-720, 1e6};
    const auto turned = draw(vol, v);
    v.rotation = {0, -80};  // 1e6 = 2778 turns - 80 degrees
    EXPECT_EQ(draw(vol, v).left.pixels, turned.left.pixels);
}

TEST(ReferenceExtremes, ParallaxAndViewingDistance) {
    auto vol = testvol::blobVolume({16, 16, 16}, {1, 1, 1}, {8, 8, 3}, 1);
    View v = tiny(32, 32);
    v.window = {0, 1000};
    v.slab.thicknessMm = 16;
    v.stereo = {10, 300};
    const auto wide = draw(vol, v);
    EXPECT_NE(wide.left.pixels, wide.right.pixels);
    // Just past the slab's near face: the nearest plane is 1 micrometre in front of the eye.
    v.stereo = {1, 8 - 0.5 * 16.0 / 48 + 0.001};
    EXPECT_GE(maxValue(draw(vol, v).left), 1);
    // Closer than the slab's near face: planes behind the eye give no sample, the rest render.
    v.stereo = {1, 0.001};
    (void)draw(vol, v);
    // Far away: nearly orthographic.
    v.stereo = {1, 1e5};
    EXPECT_GE(maxValue(draw(vol, v).left), 128);
}

TEST(ReferenceExtremes, ZoomExtremes) {
    auto vol = testvol::uniformVolume({6, 6, 6}, {1, 1, 1}, 1000);
    View v = tiny(101, 101);
    v.zoom = 0.01;  // the volume covers the central pixel only
    const auto small = draw(vol, v);
    EXPECT_EQ(small.left.at(50, 50), 255);
    EXPECT_EQ(small.left.at(49, 50), 0);
    v.zoom = 100;  // every pixel inside the volume
    const auto big = draw(vol, v);
    EXPECT_EQ(big.left.at(0, 0), 255);
}

TEST(ReferenceExtremes, DegenerateAndAnisotropicVolumes) {
    View v = tiny();
    v.window = {0, 1000};
    EXPECT_EQ(centre(v, testvol::uniformVolume({1, 1, 1}, {1, 1, 1}, 250)), 191);
    EXPECT_EQ(centre(v, testvol::uniformVolume({1, 1, 7}, {1, 1, 1}, 250)), 191);
    EXPECT_EQ(centre(v, testvol::uniformVolume({2, 2, 2}, {1, 1, 1}, 250)), 191);
    v.slab.thicknessMm = 30;
    EXPECT_EQ(centre(v, testvol::uniformVolume({4, 4, 5}, {0.1, 0.1, 10}, 250)), 191);
}

TEST(ReferenceExtremes, OnePixelAndFourKImages) {
    auto vol = testvol::uniformVolume({1, 1, 1}, {1, 1, 1}, 0);
    View v = tiny(1, 1);
    v.window = {0, 1};
    EXPECT_EQ(draw(vol, v).left.at(0, 0), 128);
    v.image = {4096, 4096, 16};
    v.slab.samplesPerSlice = 0.01;  // one plane keeps the float64 oracle quick
    const auto big = draw(vol, v);
    EXPECT_EQ(big.left.pixels.size(), 4096u * 4096u);
    EXPECT_EQ(big.left.at(2048, 2048), 32768);
    EXPECT_EQ(big.left.at(0, 0), 32768);  // the box fills the square screen
}

TEST(ReferenceExtremes, BadViewValuesAreRefusedBeforeRendering) {
    View v = View::defaults();
    for (const char* text : {R"({"window": {"width": 0}})", R"({"zoom": 1e9})", R"({"image": {"width": 0}})",
                             R"({"rotation": {"x_deg": "ninety"}})", R"({"stereo": {"parallax_deg": -1}})",
                             R"({"slab": {"center_mm": NaN}})"}) {
        EXPECT_FALSE(proto::applyViewPatchText(v, text)) << text;
    }
    EXPECT_EQ(v, View::defaults());
}
