// The projection geometry (proto/GEOMETRY.md) in float64: slab planes, rotation, eyes, ray crossings.
#include <gtest/gtest.h>

#include <cmath>

#include "slabcast/proto/Geometry.hpp"

using namespace slabcast::proto;

namespace {
const VolumeShape PAPER{{512, 512, 100}, {0.7, 0.7, 2.5}};

View withThickness(double t) {
    View v = View::defaults();
    v.slab.thicknessMm = t;
    return v;
}
}  // namespace

TEST(Geometry, VoxelCentresAndIndicesAreInverse) {
    const VolumeShape s{{4, 3, 2}, {0.5, 2, 3}};
    EXPECT_EQ(s.voxelCenterMm({0, 0, 0}), glm::dvec3(-0.75, -2, -1.5));
    EXPECT_EQ(s.voxelCenterMm({3, 2, 1}), glm::dvec3(0.75, 2, 1.5));
    EXPECT_EQ(s.continuousIndex(s.voxelCenterMm({2, 1, 1})), glm::dvec3(2, 1, 1));
    EXPECT_TRUE(s.contains({1.0, 3.0, 3.0}));
    EXPECT_FALSE(s.contains({1.0001, 0, 0}));
}

TEST(Geometry, PlaneCountFollowsThePaper) {
    // 15 slices of 2.5 mm with 3 samples per slice: the paper's 45 images.
    EXPECT_EQ(slabPlanes(withThickness(37.5), PAPER).count, 45);
    EXPECT_EQ(slabPlanes(withThickness(7.5), PAPER).count, 9);
    EXPECT_EQ(slabPlanes(View::defaults(), PAPER).count, 18);  // the default 15 mm slab
    View slice = View::defaults();
    slice.slab.thicknessMm.reset();
    EXPECT_EQ(slabPlanes(slice, PAPER).count, 3);  // null: one slice thick
    View one = withThickness(2.5);
    one.slab.samplesPerSlice = 0.01;
    EXPECT_EQ(slabPlanes(one, PAPER).count, 1);  // never fewer than one plane
}

TEST(Geometry, PlanesAreCentredOnTheSlab) {
    View v = withThickness(10);
    v.slab.centerMm = 4;
    v.slab.samplesPerSlice = 1;  // N = 4, step 2.5
    const SlabPlanes p = slabPlanes(v, PAPER);
    ASSERT_EQ(p.count, 4);
    EXPECT_DOUBLE_EQ(p.planeZMm(0), 4 - 5 + 1.25);
    EXPECT_DOUBLE_EQ(p.planeZMm(3), 4 + 5 - 1.25);
    EXPECT_EQ(p.firstInside, 0);
    EXPECT_EQ(p.lastInside, 3);
}

TEST(Geometry, OnlyPlanesInsideTheVolumeAreVisited) {
    // A slab 10x thicker than the 250 mm volume: 3000 planes, of which only the 300 inside are cast.
    View v = withThickness(2500);
    const SlabPlanes p = slabPlanes(v, PAPER);
    EXPECT_EQ(p.count, 3000);
    EXPECT_EQ(p.lastInside - p.firstInside + 1, 300);
    EXPECT_LE(std::abs(p.planeZMm(p.firstInside)), 125.0);
    EXPECT_GT(std::abs(p.planeZMm(p.firstInside - 1)), 125.0);
    EXPECT_LE(std::abs(p.planeZMm(p.lastInside)), 125.0);
    EXPECT_GT(std::abs(p.planeZMm(p.lastInside + 1)), 125.0);
    // Beyond the last slice: no plane meets the volume.
    v.slab.centerMm = 1000;
    v.slab.thicknessMm = 10;
    EXPECT_TRUE(slabPlanes(v, PAPER).empty());
}

TEST(Geometry, WeightsDecayWithDepth) {
    View v = withThickness(10);
    v.depthFalloffPerMm = 0.1;
    v.slab.samplesPerSlice = 1;
    const SlabPlanes p = slabPlanes(v, PAPER);
    EXPECT_DOUBLE_EQ(p.weight(0), std::exp(-0.1 * 0.5 * 2.5));
    EXPECT_DOUBLE_EQ(p.weight(3), std::exp(-0.1 * 3.5 * 2.5));
}

TEST(Geometry, AnglesReduceExactly) {
    EXPECT_EQ(reduceDegrees(360), 0);
    EXPECT_EQ(reduceDegrees(-720), 0);
    EXPECT_EQ(reduceDegrees(1e6), 1e6 - 2778 * 360.0);  // 280 -> -80
    EXPECT_EQ(reduceDegrees(180), -180);
    EXPECT_EQ(reduceDegrees(-190), 170);
}

TEST(Geometry, RotationsAreRightHandedAndExactAtQuarterTurns) {
    // Rx(90) turns +y into +z; Ry(90) turns +z into +x.
    EXPECT_EQ(rotationMatrix(90, 0) * glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1));
    EXPECT_EQ(rotationMatrix(0, 90) * glm::dvec3(0, 0, 1), glm::dvec3(1, 0, 0));
    EXPECT_EQ(rotationMatrix(360, -720), glm::dmat3(1.0));
    // x first, then y: Ry Rx.
    const glm::dvec3 p = rotationMatrix(90, 90) * glm::dvec3(0, 1, 0);  // y -> z (Rx) -> x (Ry)
    EXPECT_EQ(p, glm::dvec3(1, 0, 0));
    const glm::dmat3 r = rotationMatrix(33.3, -71.9);
    const glm::dmat3 identity = glm::transpose(r) * r;
    for (int c = 0; c < 3; ++c) {
        for (int k = 0; k < 3; ++k) {
            EXPECT_NEAR(identity[c][k], c == k ? 1.0 : 0.0, 1e-15);
        }
    }
}

TEST(Geometry, EyesAreOffsetSymmetricallyOffAxis) {
    View v = View::defaults();
    v.stereo.parallaxDeg = 1;
    v.stereo.distanceMm = 600;
    const auto g = stereoGeometry(v, PAPER);
    ASSERT_TRUE(g);
    const double e = 600 * std::tan(M_PI / 180);
    EXPECT_NEAR(g->eye(Eye::Left).eyeMm.x, -e, 1e-12);
    EXPECT_NEAR(g->eye(Eye::Right).eyeMm.x, e, 1e-12);
    EXPECT_EQ(g->eye(Eye::Left).eyeMm.z, -600);
    // Off-axis: both eyes look through the same screen points (no toe-in).
    EXPECT_EQ(g->eye(Eye::Left).pixelOriginMm, g->eye(Eye::Right).pixelOriginMm);
    EXPECT_FALSE(g->monoscopic);
    // Pixel (0, 0)'s screen point: Fx = 358.4 mm, square image.
    const glm::dvec3 s = g->eye(Eye::Left).screenPointMm(0, 0);
    EXPECT_NEAR(s.x, 0.5 / 512 * 358.4 - 179.2, 1e-12);
    EXPECT_NEAR(s.y, 0.5 / 512 * 358.4 - 179.2, 1e-12);
    EXPECT_EQ(s.z, 0);
}

TEST(Geometry, ScreenIsThroughTheSlabCentreAndFollowsZoomAndPan) {
    View v = View::defaults();
    v.slab.centerMm = 20;
    v.zoom = 2;
    v.panMm = {10, -5};
    v.image.width = 200;
    v.image.height = 100;
    const auto g = stereoGeometry(v, PAPER);
    ASSERT_TRUE(g);
    const double fx = 358.4 / 2, fy = fx / 2;
    const glm::dvec3 s = g->eye(Eye::Left).screenPointMm(199, 99);
    EXPECT_NEAR(s.x, 199.5 / 200 * fx - fx / 2 + 10, 1e-12);
    EXPECT_NEAR(s.y, 99.5 / 100 * fy - fy / 2 - 5, 1e-12);
    EXPECT_EQ(s.z, 20);
}

TEST(Geometry, ParallaxZeroIsMonoscopic) {
    View v = View::defaults();
    v.stereo.parallaxDeg = 0;
    const auto g = stereoGeometry(v, PAPER);
    ASSERT_TRUE(g);
    EXPECT_TRUE(g->monoscopic);
    EXPECT_EQ(g->eye(Eye::Left).eyeMm, g->eye(Eye::Right).eyeMm);
}

TEST(Geometry, RayCrossingsInFrontOnlyAndNeverParallel) {
    const glm::dvec3 eye(0, 0, -10);
    auto p = crossPlane(eye, {1, 0, 0}, 10);
    ASSERT_TRUE(p);
    EXPECT_NEAR(p->x, 2, 1e-12);
    EXPECT_FALSE(crossPlane(eye, {1, 0, 0}, -20));  // behind the eye
    EXPECT_FALSE(crossPlane(eye, {1, 0, -10}, 5));  // parallel to the planes
    EXPECT_FALSE(crossPlane(eye, eye, 5));          // degenerate ray
}

TEST(Geometry, TooManyPlanesAreRefusedWithTheField) {
    View v = withThickness(100000);
    v.slab.samplesPerSlice = 64;
    const auto g = stereoGeometry(v, PAPER);
    ASSERT_FALSE(g);
    EXPECT_EQ(g.error().code, ErrorCode::OutOfRange);
    EXPECT_NE(g.error().message.find("view.slab"), std::string::npos);
}

TEST(Geometry, DisplayMappingIsClampedAndNaNFree) {
    EXPECT_EQ(displayValue(-600, -600, 1500), 0.5);
    EXPECT_EQ(displayValue(1e9, 0, 1e-6), 1);
    EXPECT_EQ(displayValue(-1e9, 0, 1e-6), 0);
    EXPECT_EQ(displayValue(std::nan(""), 0, 1), 0);
    EXPECT_EQ(quantize(0.5, 8), 128);
    EXPECT_EQ(quantize(1, 16), 65535);
    EXPECT_EQ(quantize(2, 8), 255);
}
