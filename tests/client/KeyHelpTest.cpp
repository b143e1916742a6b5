// The viewer's one key table (client/native/KeyHelp): every action has a key, no key does two
// things, and the help text is the table's.

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "KeyHelp.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::viewer {
namespace {

TEST(KeyHelp, EveryKeyIsBoundOnceAndEveryActionHasAKey) {
    std::map<int, int> timesBound;
    std::set<KeyAction> actions;
    for (const Binding& b : bindings()) {
        for (int key : b.keys) {
            timesBound[key]++;
        }
        if (!b.keys.empty()) {
            actions.insert(b.action);
        }
    }
    for (const auto& [key, times] : timesBound) {
        EXPECT_EQ(times, 1) << "key " << key << " is bound " << times << " times";
    }
    EXPECT_EQ(actions.size(), static_cast<std::size_t>(KeyAction::Quit) + 1) << "an action without a key";
}

TEST(KeyHelp, KeysFindTheirActions) {
    EXPECT_EQ(bindingForKey(keys::ESCAPE)->action, KeyAction::Quit);
    EXPECT_EQ(bindingForKey('M')->action, KeyAction::CycleMode);
    EXPECT_EQ(bindingForKey(keys::KP_ADD)->action, KeyAction::ParallaxUp);
    EXPECT_EQ(bindingForKey(keys::EQUAL)->action, KeyAction::ParallaxUp);
    EXPECT_EQ(bindingForKey(keys::F1)->action, KeyAction::Help);
    EXPECT_EQ(bindingForKey('H')->action, KeyAction::Help);
    EXPECT_FALSE(bindingForKey('X'));
    EXPECT_FALSE(bindingForKey(keys::ESCAPE + 1000));
    // 1..9 are the first nine presets, 0 the tenth.
    for (int digit = 1; digit <= 9; ++digit) {
        const auto b = bindingForKey('0' + digit);
        ASSERT_TRUE(b);
        EXPECT_EQ(b->action, KeyAction::Preset);
        EXPECT_EQ(b->index, digit - 1);
    }
    EXPECT_EQ(bindingForKey('0')->index, 9);
    EXPECT_GE(proto::windowPresets().size(), 5u) << "the help promises presets on the digit keys";
}

TEST(KeyHelp, TheHelpTextIsTheTable) {
    const std::string text = keyHelpText();
    std::size_t lines = 0;
    for (const Binding& b : bindings()) {
        if (b.label.empty()) {
            EXPECT_TRUE(b.doc.empty()) << "a binding that shares the line above has no text of its own";
            continue;
        }
        ++lines;
        EXPECT_NE(text.find(std::string(b.label)), std::string::npos) << b.label;
        EXPECT_NE(text.find(std::string(b.doc)), std::string::npos) << b.doc;
    }
    EXPECT_EQ(keyBindings().size(), lines);
    EXPECT_EQ(static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')), lines + 1);
    // A label names the keys of its binding and the unlabelled ones after it: "[ ]", "L R".
    EXPECT_NE(text.find("[ ]"), std::string::npos);
    EXPECT_NE(text.find("Esc"), std::string::npos);
}

}  // namespace
}  // namespace slabcast::viewer
