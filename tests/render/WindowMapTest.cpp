// The host window/level map (render/WindowMap.hpp) against the float64 reference mapping
// (proto::displayValue, proto::quantize): at most one count apart, and that only on a rounding edge;
// no-sample, NaN and infinite inputs at the extremes of every window.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "render/WindowMap.hpp"
#include "slabcast/proto/Geometry.hpp"

using slabcast::proto::View;
using slabcast::render::PROJECTION_NO_SAMPLE;
using slabcast::render::windowMap;

namespace {

std::vector<uint16_t> mapped(const std::vector<float>& hu, View::Window w, int bits) {
    std::vector<uint16_t> out(hu.size(), 0xBEEF);
    windowMap(hu, w, bits, out);
    return out;
}

int reference(float hu, View::Window w, int bits) {
    return slabcast::proto::quantize(slabcast::proto::displayValue(hu, w.level, w.width), bits);
}

}  // namespace

TEST(WindowMapTest, MatchesTheReferenceWithinOneCountOnEveryWindow) {
    std::vector<float> hu;
    for (float v = -33000.0f; v <= 33000.0f; v += 0.37f) {
        hu.push_back(v);
    }
    // An odd length, so any vector remainder is exercised too.
    hu.push_back(12.5f);
    const View::Window windows[] = {{-600, 1500}, {50, 350},  {400, 1800}, {40, 80}, {0, 1e-3},
                                    {-32768, 1},  {32767, 1}, {0, 65536},  {0, 1e6}, {-1000.25, 0.5}};
    for (int bits : {8, 16}) {
        for (const View::Window& w : windows) {
            const std::vector<uint16_t> out = mapped(hu, w, bits);
            std::size_t offByOne = 0;
            for (std::size_t i = 0; i < hu.size(); ++i) {
                const int want = reference(hu[i], w, bits);
                const int diff = std::abs(int(out[i]) - want);
                ASSERT_LE(diff, 1) << "hu " << hu[i] << " window " << w.level << "/" << w.width << " bits "
                                   << bits;
                offByOne += diff;
            }
            // float32 against float64: only values within float rounding of a count's edge differ,
            // about scale x 2^-23 counts wide, so a larger share at 16 bits.
            EXPECT_LE(double(offByOne) / double(hu.size()), bits == 16 ? 5e-3 : 1e-3)
                << "window " << w.level << "/" << w.width << " bits " << bits;
        }
    }
}

TEST(WindowMapTest, NoSampleNanAndInfinitiesAreSafe) {
    const float inf = std::numeric_limits<float>::infinity();
    const std::vector<float> hu = {
        PROJECTION_NO_SAMPLE, std::numeric_limits<float>::quiet_NaN(), -inf, inf, -1.0e29f, 1.0e30f};
    for (int bits : {8, 16}) {
        const int top = bits == 16 ? 65535 : 255;
        for (View::Window w : {View::Window{-600, 1500}, View::Window{0, 1e-3}, View::Window{-32768, 1e6}}) {
            const std::vector<uint16_t> out = mapped(hu, w, bits);
            EXPECT_EQ(out[0], 0) << "no sample";
            EXPECT_EQ(out[1], 0) << "NaN";
            EXPECT_EQ(out[2], 0) << "-inf";
            EXPECT_EQ(out[3], top) << "+inf";
            EXPECT_EQ(out[4], 0);
            EXPECT_EQ(out[5], top);
        }
    }
}

TEST(WindowMapTest, WritesExactlyTheGivenSpan) {
    std::vector<float> hu(7, 100.0f);
    std::vector<uint16_t> out(9, 0xBEEF);
    windowMap(hu, {100, 10}, 8, std::span<uint16_t>(out).subspan(1, 7));
    EXPECT_EQ(out.front(), 0xBEEF);
    EXPECT_EQ(out.back(), 0xBEEF);
    for (std::size_t i = 1; i < 8; ++i) {
        EXPECT_EQ(out[i], 128);  // g = 0.5: round(127.5) = 128
    }
}
