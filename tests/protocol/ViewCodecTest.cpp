// The view codec: defaults, partial updates, and every kind of bad value, each refused with a message
// that names the field, its range and the value received.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "slabcast/proto/ViewCodec.hpp"

using namespace slabcast::proto;
using nlohmann::json;

TEST(ViewCodec, DefaultsComeFromTheSchema) {
    const View& v = View::defaults();
    EXPECT_EQ(v.window.level, -600);
    EXPECT_EQ(v.window.width, 1500);
    ASSERT_TRUE(v.slab.thicknessMm.has_value()) << "a first picture with depth: a thick slab";
    EXPECT_EQ(*v.slab.thicknessMm, 15);
    EXPECT_EQ(v.slab.centerMm, 0);
    EXPECT_EQ(v.slab.samplesPerSlice, 3);
    EXPECT_EQ(v.rotation.xDeg, 0);
    EXPECT_EQ(v.mode, ProjectionMode::Mip);
    EXPECT_EQ(v.depthFalloffPerMm, 0);
    EXPECT_EQ(v.stereo.parallaxDeg, 1);
    EXPECT_EQ(v.stereo.distanceMm, 600);
    EXPECT_EQ(v.zoom, 1);
    EXPECT_EQ(v.panMm[0], 0);
    EXPECT_EQ(v.image.width, 512);
    EXPECT_EQ(v.image.height, 512);
    EXPECT_EQ(v.image.bits, 8);
}

TEST(ViewCodec, EverySchemaFieldRoundTrips) {
    const json j = viewToJson(View::defaults());
    View v = View::defaults();
    v.window.level = 123;
    ASSERT_TRUE(applyViewPatch(v, j));
    EXPECT_EQ(v, View::defaults());
    EXPECT_EQ(j.at("window").at("level"), -600);
    EXPECT_EQ(j.at("slab").at("thickness_mm"), 15);
    EXPECT_EQ(j.at("mode"), "mip");
    EXPECT_EQ(viewFieldSpecs().size(), 16u);
}

TEST(ViewCodec, APartialObjectChangesOnlyWhatItNames) {
    View v = View::defaults();
    ASSERT_TRUE(applyViewPatchText(v, R"({"window": {"width": 80}, "mode": "mean", "pan_mm": [1.5, -2]})"));
    EXPECT_EQ(v.window.width, 80);
    EXPECT_EQ(v.window.level, -600);
    EXPECT_EQ(v.mode, ProjectionMode::Mean);
    EXPECT_EQ(v.panMm[0], 1.5);
    EXPECT_EQ(v.panMm[1], -2);
    EXPECT_EQ(v.image.width, 512);
    ASSERT_TRUE(applyViewPatchText(v, R"({"slab": {"thickness_mm": 37.5}})"));
    EXPECT_EQ(v.slab.thicknessMm.value(), 37.5);
    ASSERT_TRUE(applyViewPatchText(v, R"({"slab": {"thickness_mm": null}})"));
    EXPECT_FALSE(v.slab.thicknessMm.has_value()) << "null: one slice";
}

TEST(ViewCodec, IntegersAcceptIntegralFloats) {
    View v = View::defaults();
    ASSERT_TRUE(applyViewPatchText(v, R"({"image": {"width": 64.0, "bits": 16}})"));
    EXPECT_EQ(v.image.width, 64);
    EXPECT_EQ(v.image.bits, 16);
}

TEST(ViewCodec, UnknownFieldsAreIgnoredAndListed) {
    View v = View::defaults();
    std::vector<std::string> ignored;
    ASSERT_TRUE(applyViewPatchText(v, R"({"colour": "red", "window": {"gamma": 2, "level": 5}})", &ignored));
    EXPECT_EQ(v.window.level, 5);
    ASSERT_EQ(ignored.size(), 2u);
    EXPECT_EQ(ignored[0], "view.colour");
    EXPECT_EQ(ignored[1], "view.window.gamma");
}

struct BadCase {
    const char* text;
    ErrorCode code;
    const char* mentions;  // must appear in the message
};

class ViewCodecBad : public testing::TestWithParam<BadCase> {};

TEST_P(ViewCodecBad, IsRefusedAndLeavesTheViewUnchanged) {
    View v = View::defaults();
    v.window.level = 7;
    const View before = v;
    const auto r = applyViewPatchText(v, GetParam().text);
    ASSERT_FALSE(r) << GetParam().text;
    EXPECT_EQ(r.error().code, GetParam().code) << r.error().message;
    EXPECT_NE(r.error().message.find(GetParam().mentions), std::string::npos) << r.error().message;
    EXPECT_EQ(v, before);
}

INSTANTIATE_TEST_SUITE_P(
    All, ViewCodecBad,
    testing::Values(BadCase{R"({"window": {"width": 0}})", ErrorCode::OutOfRange,
                            "view.window.width must be a number in [1e-06"},
                    BadCase{R"({"window": {"width": -5}})", ErrorCode::OutOfRange, "got -5"},
                    BadCase{R"({"window": {"level": "high"}})", ErrorCode::BadField, "view.window.level"},
                    BadCase{R"({"window": 3})", ErrorCode::BadField, "view.window must be an object"},
                    BadCase{R"({"window": {"level": NaN}})", ErrorCode::BadJson, "not valid JSON"},
                    BadCase{R"({"window": {"level": Infinity}})", ErrorCode::BadJson, "not valid JSON"},
                    BadCase{R"({"window": {"level": 1e400}})", ErrorCode::BadJson, "not valid JSON"},
                    BadCase{R"({"window": {"level": 1e300}})", ErrorCode::OutOfRange, "got 1e+300"},
                    BadCase{R"({"mode": "max"})", ErrorCode::OutOfRange, "one of \"mip\" \"minip\" \"mean\""},
                    BadCase{R"({"mode": 1})", ErrorCode::BadField, "view.mode"},
                    BadCase{R"({"image": {"bits": 12}})", ErrorCode::OutOfRange, "one of 8 16"},
                    BadCase{R"({"image": {"width": 0}})", ErrorCode::OutOfRange, "an integer in [1, 8192]"},
                    BadCase{R"({"image": {"width": 100000}})", ErrorCode::OutOfRange, "got 100000"},
                    BadCase{R"({"image": {"width": 12.5}})", ErrorCode::BadField, "view.image.width"},
                    BadCase{R"({"image": {"width": true}})", ErrorCode::BadField, "view.image.width"},
                    BadCase{R"({"pan_mm": [1]})", ErrorCode::BadField, "an array of 2 numbers"},
                    BadCase{R"({"pan_mm": [1, "x"]})", ErrorCode::BadField, "view.pan_mm"},
                    BadCase{R"({"pan_mm": [1, 1e9]})", ErrorCode::OutOfRange, "view.pan_mm"},
                    BadCase{R"({"stereo": {"parallax_deg": 90}})", ErrorCode::OutOfRange, "[0, 45] deg"},
                    BadCase{R"({"stereo": {"distance_mm": 0}})", ErrorCode::OutOfRange,
                            "view.stereo.distance_mm"},
                    BadCase{R"({"slab": {"thickness_mm": 0}})", ErrorCode::OutOfRange, "or null"},
                    BadCase{R"({"zoom": null})", ErrorCode::BadField, "view.zoom"},
                    BadCase{R"([1, 2])", ErrorCode::BadField, "view must be a JSON object"},
                    BadCase{R"({"window": {"level": 5}, "zoom": 0})", ErrorCode::OutOfRange, "view.zoom"},
                    BadCase{"{", ErrorCode::BadJson, "not valid JSON"}));

TEST(ViewCodec, NonFiniteNumbersBuiltInCodeAreRefused) {
    View v = View::defaults();
    for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                       -std::numeric_limits<double>::infinity()}) {
        const auto r = applyViewPatch(v, json{{"rotation", {{"x_deg", bad}}}});
        ASSERT_FALSE(r);
        EXPECT_EQ(r.error().code, ErrorCode::OutOfRange);
    }
    EXPECT_EQ(v, View::defaults());
}
