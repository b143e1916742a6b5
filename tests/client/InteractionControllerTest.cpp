// The viewer's input mapping without a window: drags, wheel notches and keys become partial views in
// the documented ranges, and a burst of them is one command.

#include <gtest/gtest.h>

#include "InteractionController.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::viewer {
namespace {

using nlohmann::json;
using Drag = InteractionController::Drag;

const json VOLUME = {{"id", "v"}, {"dims", {100, 100, 40}}, {"spacing_mm", {0.5, 0.5, 2.5}}};

TEST(InteractionControllerTest, ABurstOfDragsIsOneCommandBuiltOnItself) {
    InteractionController c;
    c.setContext(proto::View::defaults(), VOLUME, 500);
    c.drag(Drag::WindowLevel, 10, 0);
    c.drag(Drag::WindowLevel, 10, 0);
    c.drag(Drag::WindowLevel, 0, 50);
    auto command = c.take();
    ASSERT_TRUE(command);
    EXPECT_NEAR(command->patch["window"]["width"].get<double>(), 1500 * std::exp(0.1), 1e-6);
    EXPECT_GT(command->patch["window"]["level"].get<double>(), -600);
    EXPECT_FALSE(c.take()) << "taken once";
}

TEST(InteractionControllerTest, WheelStepsBySliceAndThicknessStartsFromOneSlice) {
    InteractionController c;
    proto::View oneSlice = proto::View::defaults();
    oneSlice.slab.thicknessMm.reset();  // null: one slice of the volume
    c.setContext(oneSlice, VOLUME, 500);
    c.slabSteps(2);
    c.thicknessSteps(1);
    auto command = c.take();
    ASSERT_TRUE(command);
    EXPECT_DOUBLE_EQ(command->patch["slab"]["center_mm"].get<double>(), 5.0);
    EXPECT_DOUBLE_EQ(command->patch["slab"]["thickness_mm"].get<double>(), 2.5 * 1.15);

    c.setContext(proto::View::defaults(), VOLUME, 500);
    c.thicknessSteps(1);
    command = c.take();
    ASSERT_TRUE(command);
    EXPECT_DOUBLE_EQ(command->patch["slab"]["thickness_mm"].get<double>(), 15 * 1.15)
        << "from the default slab";
}

TEST(InteractionControllerTest, ValuesStayInTheirDocumentedRanges) {
    InteractionController c;
    c.setContext(proto::View::defaults(), VOLUME, 500);
    for (int i = 0; i < 400; ++i) {
        c.parallaxSteps(1);
        c.zoomBy(0.5);
        c.drag(Drag::WindowLevel, -1000, 0);
    }
    proto::View v = proto::View::defaults();
    auto command = c.take();
    ASSERT_TRUE(command);
    ASSERT_TRUE(proto::applyViewPatch(v, command->patch)) << command->patch.dump();
    EXPECT_DOUBLE_EQ(v.stereo.parallaxDeg, 45);
    EXPECT_DOUBLE_EQ(v.zoom, 0.001);
    EXPECT_GT(v.window.width, 0);
}

TEST(InteractionControllerTest, ModesCycleAndPresetsNameThemselves) {
    InteractionController c;
    c.setContext(proto::View::defaults(), VOLUME, 500);
    c.cycleMode();
    c.preset("bone");
    auto command = c.take();
    ASSERT_TRUE(command);
    EXPECT_EQ(command->patch["mode"], "minip");
    EXPECT_EQ(command->preset, "bone");
    EXPECT_EQ(command->patch["window"]["level"], 400);
}

TEST(InteractionControllerTest, ResetKeepsTheImageSize) {
    proto::View v = proto::View::defaults();
    v.image.width = 300;
    v.rotation.yDeg = 40;
    InteractionController c;
    c.setContext(v, VOLUME, 500);
    c.reset(proto::View::defaults());
    auto command = c.take();
    ASSERT_TRUE(command);
    EXPECT_EQ(command->patch["image"]["width"], 300);
    EXPECT_EQ(command->patch["rotation"]["y_deg"], 0);
}

}  // namespace
}  // namespace slabcast::viewer
