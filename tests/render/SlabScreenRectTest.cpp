// The GL cast's screen rectangle (render/gl/SlabScreenRect.hpp) against a per-pixel float64 walk of
// the slab's planes: every pixel whose ray meets a plane inside the box lies in the rectangle, and
// the rectangle is no wider than those pixels plus its margin where the whole box is in front of the
// eye. The conformance suite then checks that the GL images, cast only inside it, are unchanged.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "render/gl/SlabScreenRect.hpp"

using namespace slabcast;
using proto::Eye;
using proto::View;
using render::gl::PixelRect;
using render::gl::SLAB_RECT_MARGIN_PX;
using render::gl::slabScreenRect;

namespace {

// The bounding box of the pixels that sample at least one plane, as the reference decides it.
PixelRect sampledPixels(const proto::StereoGeometry& g, Eye eye, int width, int height) {
    const proto::EyeRays& rays = g.eye(eye);
    const glm::dvec3 half = g.volume.extentMm() * 0.5;
    PixelRect box{width, height, 0, 0};
    for (int v = 0; v < height; ++v) {
        for (int u = 0; u < width; ++u) {
            bool hit = false;
            for (int n = g.planes.firstInside; n <= g.planes.lastInside && !hit; ++n) {
                const auto p = proto::crossPlane(rays.eyeMm, rays.screenPointMm(u, v), g.planes.planeZMm(n));
                hit = p && std::abs(p->x) <= half.x && std::abs(p->y) <= half.y;
            }
            if (hit) {
                box = {std::min(box.x0, u), std::min(box.y0, v), std::max(box.x1, u + 1),
                       std::max(box.y1, v + 1)};
            }
        }
    }
    return box;
}

struct RectCase {
    double zoom, panX, panY, rotX, rotY, parallax, distance, centre, thickness;
};

View viewOf(const RectCase& c, int width, int height) {
    View v = View::defaults();
    v.image = {width, height, 8};
    v.zoom = c.zoom;
    v.panMm = {c.panX, c.panY};
    v.rotation = {c.rotX, c.rotY};
    v.stereo.parallaxDeg = c.parallax;
    if (c.distance > 0) {
        v.stereo.distanceMm = c.distance;
    }
    v.slab.centerMm = c.centre;
    v.slab.thicknessMm = c.thickness;
    return v;
}

std::string describe(const RectCase& c) {
    return "zoom " + std::to_string(c.zoom) + " pan " + std::to_string(c.panX) + "," +
           std::to_string(c.panY) + " rotation " + std::to_string(c.rotX) + "," + std::to_string(c.rotY) +
           " parallax " + std::to_string(c.parallax) + " distance " + std::to_string(c.distance) +
           " centre " + std::to_string(c.centre) + " thickness " + std::to_string(c.thickness);
}

}  // namespace

TEST(SlabScreenRectTest, HoldsEverySampledPixelAndLittleMore) {
    const proto::VolumeShape shape{{40, 32, 24}, {1.0, 1.2, 2.0}};
    const int width = 72, height = 56;
    const RectCase cases[] = {
        {1, 0, 0, 0, 0, 1, 0, 0, 10},        {0.5, 0, 0, 0, 0, 2, 0, 0, 40},
        {0.3, 10, -8, 0, 0, 1, 0, 5, 20},    {0.4, 0, 0, 30, 20, 1, 0, 0, 30},
        {0.25, 5, 5, -60, 45, 3, 0, 0, 48},  {2, 0, 0, 10, -15, 1, 0, 0, 5},
        {0.6, 0, 0, 80, 0, 1, 0, 0, 40},     {0.6, 0, 0, 0, 89, 1, 0, 0, 40},
        {0.5, 0, 0, 170, -120, 4, 0, 0, 30}, {0.3, 0, 0, 20, 20, 1, 120, 0, 40},
        {0.2, 30, 0, 0, 0, 1, 0, 0, 10},     {1, 0, 0, 45, 45, 0, 0, 0, 48},
    };
    int partial = 0;  // eyes whose rectangle is less than the image
    for (const RectCase& c : cases) {
        const auto g = proto::stereoGeometry(viewOf(c, width, height), shape);
        ASSERT_TRUE(g) << describe(c);
        for (Eye eye : {Eye::Left, Eye::Right}) {
            const PixelRect rect = slabScreenRect(*g, eye, width, height);
            const PixelRect sampled = sampledPixels(*g, eye, width, height);
            const std::string what = describe(c) + (eye == Eye::Left ? " left" : " right");
            if (sampled.empty()) {
                continue;
            }
            EXPECT_LE(rect.x0, sampled.x0) << what;
            EXPECT_LE(rect.y0, sampled.y0) << what;
            EXPECT_GE(rect.x1, sampled.x1) << what;
            EXPECT_GE(rect.y1, sampled.y1) << what;
            // Unless the eye sits inside the slab's projection cone (the whole image), the rectangle
            // is the sampled pixels' box, widened by the margin and a pixel of rounding.
            if (rect.pixels() < static_cast<long long>(width) * height) {
                ++partial;
                const int slack = SLAB_RECT_MARGIN_PX + 2;
                EXPECT_GE(rect.x0, sampled.x0 - slack) << what;
                EXPECT_GE(rect.y0, sampled.y0 - slack) << what;
                EXPECT_LE(rect.x1, sampled.x1 + slack) << what;
                EXPECT_LE(rect.y1, sampled.y1 + slack) << what;
            }
        }
    }
    EXPECT_GE(partial, 16);  // the cases above are mostly zoomed out: the bound must be tight there
}

TEST(SlabScreenRectTest, ZoomedOutViewsCoverASmallPartOfTheImage) {
    const proto::VolumeShape shape{{64, 64, 40}, {0.7, 0.7, 2.5}};
    const auto g = proto::stereoGeometry(viewOf({0.5, 0, 0, 0, 0, 1, 0, 0, 20}, 128, 128), shape);
    ASSERT_TRUE(g);
    for (Eye eye : {Eye::Left, Eye::Right}) {
        const PixelRect rect = slabScreenRect(*g, eye, 128, 128);
        // At zoom 1/2 the volume's width is about half the image's: about a quarter of its pixels.
        EXPECT_GT(rect.pixels(), 128 * 128 / 5);
        EXPECT_LT(rect.pixels(), 128 * 128 / 3);
    }
}

TEST(SlabScreenRectTest, ASlabOutsideTheVolumeCastsNothing) {
    const proto::VolumeShape shape{{16, 16, 10}, {1, 1, 1}};
    const auto g = proto::stereoGeometry(viewOf({1, 0, 0, 0, 0, 1, 0, 500, 4}, 32, 32), shape);
    ASSERT_TRUE(g);
    ASSERT_TRUE(g->planes.empty());
    EXPECT_TRUE(slabScreenRect(*g, Eye::Left, 32, 32).empty());
}
