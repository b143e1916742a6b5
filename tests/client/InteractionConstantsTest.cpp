// The interaction constants slabcast-view uses are proto/interaction.json's, every one, exactly (the
// browser's side of the same check is tests/protocol/interaction-constants.mjs).

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "InteractionConstants.hpp"

namespace slabcast::interaction {
namespace {

TEST(InteractionConstants, TheGeneratedHeaderHoldsEveryConstantOfTheJson) {
    std::ifstream in(SLABCAST_INTERACTION_JSON);
    ASSERT_TRUE(in) << SLABCAST_INTERACTION_JSON;
    const auto doc = nlohmann::json::parse(in);
    const auto& constants = doc.at("constants");
    EXPECT_EQ(ALL.size(), constants.size());
    std::set<std::string> seen;
    for (const auto& [name, value] : ALL) {
        ASSERT_TRUE(constants.contains(std::string(name))) << name;
        EXPECT_EQ(value, constants.at(std::string(name)).at("value").get<double>()) << name;
        seen.insert(std::string(name));
    }
    EXPECT_EQ(seen.size(), constants.size());
    // The names the native client's code uses are among them (a rename in the JSON breaks the build).
    EXPECT_GT(THICKNESS_STEP, 1.0);
    EXPECT_GT(ZOOM_WHEEL_STEP, 1.0);
    EXPECT_GE(SLAB_FAST_STEPS, 1.0);
}

}  // namespace
}  // namespace slabcast::interaction
