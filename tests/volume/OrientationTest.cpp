// toCanonical: every permutation and flip comes back to the canonical grid; oblique axes are refused.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "VolumeTestSupport.hpp"
#include "volume/Orientation.hpp"

using namespace slabcast::volume;
using namespace slabcast::volume::test;
using slabcast::proto::ErrorCode;

TEST(Orientation, EveryPermutationAndFlipComesBack) {
    const Volume truth = makeTruth({5, 4, 3}, {0.7, 0.9, 2.5}, {-12.5, 30.25, -80.0});
    for (const FileLayout& layout : allLayouts()) {
        auto v = toCanonical(layOut(truth, layout), "grid");
        ASSERT_TRUE(v) << v.error().message;
        expectSameGrid(truth, *v, 1e-12);
    }
}

TEST(Orientation, MapsAxesAndDirections) {
    auto m = mapAxes({glm::dvec3{0, 0, -2}, glm::dvec3{0.5, 0, 0}, glm::dvec3{0, 1, 0}}, "f");
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_EQ(m->patientAxis, (std::array<int, 3>{2, 0, 1}));
    EXPECT_EQ(m->reversed, (std::array<bool, 3>{true, false, false}));
}

TEST(Orientation, AcceptsAxesWithinThreeDegrees) {
    const double r = 2.9 * M_PI / 180.0;
    auto m = mapAxes({glm::dvec3{std::cos(r), std::sin(r), 0}, glm::dvec3{-std::sin(r), std::cos(r), 0},
                      glm::dvec3{0, 0, 1}},
                     "f");
    EXPECT_TRUE(m);
    EXPECT_NEAR(deviationFromAxisDeg({std::cos(r), std::sin(r), 0}), 2.9, 1e-9);
}

TEST(Orientation, RefusesObliqueAxesNamingFileAxisAndAngle) {
    const double r = 4.0 * M_PI / 180.0;
    auto m = mapAxes({glm::dvec3{1, 0, 0}, glm::dvec3{0, std::cos(r), std::sin(r)},
                      glm::dvec3{0, -std::sin(r), std::cos(r)}},
                     "scan.nii");
    ASSERT_FALSE(m);
    EXPECT_EQ(m.error().code, ErrorCode::Unsupported);
    EXPECT_EQ(m.error().message.rfind("scan.nii: oblique volume: voxel axis j is 4.0 deg", 0), 0u)
        << m.error().message;
}

TEST(Orientation, RefusesDegenerateAxes) {
    auto zero = mapAxes({glm::dvec3{1, 0, 0}, glm::dvec3{0, 0, 0}, glm::dvec3{0, 0, 1}}, "f");
    ASSERT_FALSE(zero);
    EXPECT_EQ(zero.error().code, ErrorCode::CorruptData);
    auto nan = mapAxes({glm::dvec3{1, 0, 0}, glm::dvec3{0, NAN, 0}, glm::dvec3{0, 0, 1}}, "f");
    ASSERT_FALSE(nan);
    auto twice = mapAxes({glm::dvec3{1, 0, 0}, glm::dvec3{-2, 0, 0}, glm::dvec3{0, 0, 1}}, "f");
    ASSERT_FALSE(twice);
    EXPECT_NE(twice.error().message.find("both run left-right"), std::string::npos) << twice.error().message;
}
