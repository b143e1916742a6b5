#pragma once
// The viewer's key and mouse bindings, in one table: ViewerWindow dispatches keys through it
// (bindingForKey), and --help and the help key (H, F1) print it (keyHelpText), so the handlers and
// the help cannot disagree. Pure, no GLFW; any thread.

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace slabcast::viewer {

// What a key does; ViewerWindow has one handler for each.
enum class KeyAction {
    Preset,  // window preset keyIndex (1..9, 0: presets 0..9)
    CycleMode,
    ParallaxUp,
    ParallaxDown,
    SlabForward,  // shift: ten slices
    SlabBack,
    Thicker,
    Thinner,
    NextStereo,
    QuadBuffer,
    Anaglyph,
    Interlaced,
    SideBySide,
    Checkerboard,
    LeftOnly,
    RightOnly,
    SwapEyes,
    Overlay,
    Help,
    Reset,
    Screenshot,
    Quit,
};

// Key codes as GLFW numbers them (printable keys are their ASCII upper case); ViewerWindow checks
// each against GLFW's own constant at compile time.
namespace keys {
inline constexpr int ESCAPE = 256;
inline constexpr int UP = 265;
inline constexpr int DOWN = 264;
inline constexpr int F1 = 290;
inline constexpr int KP_SUBTRACT = 333;
inline constexpr int KP_ADD = 334;
inline constexpr int EQUAL = '=';
inline constexpr int MINUS = '-';
inline constexpr int LEFT_BRACKET = '[';
inline constexpr int RIGHT_BRACKET = ']';
}  // namespace keys

struct Binding {
    std::string_view label;  // the key or gesture, as the help shows it
    std::string_view doc;    // what it does
    // Keys that do it (empty: a mouse gesture, which ViewerWindow's mouse handlers implement).
    std::vector<int> keys;
    KeyAction action = KeyAction::Quit;
};

// Every binding, in the order the help shows them.
const std::vector<Binding>& bindings();

struct KeyBinding {
    KeyAction action;
    int index = 0;  // for Preset: which preset (the position of the key in its binding's keys)
};
// What a key does; nothing for a key that is not bound.
std::optional<KeyBinding> bindingForKey(int key);

// {"key or gesture", "what it does"}, in the order they are shown.
std::vector<std::pair<std::string_view, std::string_view>> keyBindings();
std::string keyHelpText();

}  // namespace slabcast::viewer
