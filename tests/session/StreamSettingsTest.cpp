// The settings message's fields come from messages.json: the server's defaults, the members each key
// goes to (every field bound, none other), the echo, and the one rule that a fixed knob without a
// target clears the targets.

#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "session/StreamSettings.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/SettingsSchema.hpp"

namespace slabcast::session {
namespace {

using nlohmann::json;

TEST(StreamSettings, TheServersDefaultsAreTheSchemas) {
    const StreamSettings d = StreamSettings::serverDefaults();
    const json echoed = settingsToJson(d);
    for (const auto& spec : proto::settingSpecs()) {
        ASSERT_TRUE(echoed.contains(spec.name)) << spec.name;
        EXPECT_EQ(echoed.at(spec.name), spec.defaultValue) << spec.name;
    }
    EXPECT_EQ(echoed.size(), proto::settingSpecs().size()) << "no field the schema lacks";
    EXPECT_EQ(d.finalEncoding, proto::Encoding::ZstdDelta);
    EXPECT_EQ(d.interactiveTargetMs, 33.0);
    const StreamSettings plain;
    EXPECT_FALSE(plain.interactiveTargetMs) << "a plain StreamSettings has no target";
    EXPECT_EQ(plain.jpegQuality, d.jpegQuality);
}

TEST(StreamSettings, EveryFieldOfAMessageReachesItsMember) {
    StreamSettings s = StreamSettings::serverDefaults();
    applySettings(s, {{"encoding", "png"},
                      {"interactive_encoding", "raw"},
                      {"jpeg_quality", 40},
                      {"interactive", false},
                      {"interactive_target_ms", 12.5},
                      {"max_error_counts", 1.5}});
    EXPECT_EQ(s.finalEncoding, proto::Encoding::Png);
    EXPECT_EQ(s.interactiveEncoding, proto::Encoding::Raw);
    EXPECT_EQ(s.jpegQuality, 40);
    EXPECT_FALSE(s.interactive);
    EXPECT_EQ(s.interactiveTargetMs, 12.5);
    EXPECT_EQ(s.maxErrorCounts, 1.5);
    applySettings(s, {{"max_error_counts", nullptr}});
    EXPECT_FALSE(s.maxErrorCounts);
    EXPECT_EQ(s.interactiveTargetMs, 12.5) << "a message changes only what it names";
}

TEST(StreamSettings, AFixedKnobWithoutATargetClearsTheTargets) {
    StreamSettings s = StreamSettings::serverDefaults();
    applySettings(s, {{"interactive_scale", 4}});
    EXPECT_EQ(s.interactiveScale, 4);
    EXPECT_FALSE(s.interactiveTargetMs);
    s = StreamSettings::serverDefaults();
    applySettings(s, {{"interactive_plane_step", 2}, {"max_error_counts", 2}});
    EXPECT_EQ(s.interactiveTargetMs, 33.0) << "a target beside the knob: the targets stay";
    EXPECT_EQ(s.maxErrorCounts, 2.0);
    s = StreamSettings::serverDefaults();
    applySettings(s, {{"jpeg_quality", 50}});
    EXPECT_EQ(s.interactiveTargetMs, 33.0) << "not a knob";
    EXPECT_TRUE(proto::clearsTargets([](std::string_view k) { return k == "interactive_window_cull"; }));
    EXPECT_FALSE(proto::clearsTargets([](std::string_view k) { return k == "encoding"; }));
}

}  // namespace
}  // namespace slabcast::session
