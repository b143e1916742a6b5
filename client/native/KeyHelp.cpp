#include "KeyHelp.hpp"

#include <algorithm>

namespace slabcast::viewer {

const std::vector<Binding>& bindings() {
    using A = KeyAction;
    static const std::vector<Binding> table = {
        {"left drag", "window/level: right = wider, down = higher level", {}, {}},
        {"ctrl + left drag", "rotate (x: up/down, y: left/right)", {}, {}},
        {"right drag", "pan", {}, {}},
        {"middle drag", "zoom (up = in)", {}, {}},
        {"wheel", "slab position (one slice a notch)", {}, {}},
        {"shift + wheel", "slab thickness", {}, {}},
        {"ctrl + wheel", "zoom", {}, {}},
        {"[ ]", "slab thinner / thicker", {keys::LEFT_BRACKET}, A::Thinner},
        {"", "", {keys::RIGHT_BRACKET}, A::Thicker},
        {"Up Down", "slab position (shift: ten slices)", {keys::UP}, A::SlabForward},
        {"", "", {keys::DOWN}, A::SlabBack},
        {"M", "projection mode: mip, minip, mean", {'M'}, A::CycleMode},
        {"1..9, 0",
         "window presets (lung, mediastinum, bone, ...)",
         {'1', '2', '3', '4', '5', '6', '7', '8', '9', '0'},
         A::Preset},
        {"+ -", "parallax up / down", {keys::EQUAL, keys::KP_ADD}, A::ParallaxUp},
        {"", "", {keys::MINUS, keys::KP_SUBTRACT}, A::ParallaxDown},
        {"S", "next stereo mode", {'S'}, A::NextStereo},
        {"Q", "quad-buffered stereo (when the display has a stereo visual)", {'Q'}, A::QuadBuffer},
        {"A", "anaglyph; again: next colour mask (red-cyan, green-magenta, amber-blue)", {'A'}, A::Anaglyph},
        {"I", "row-interlaced; again: column-interlaced", {'I'}, A::Interlaced},
        {"B", "side-by-side; again: top-bottom", {'B'}, A::SideBySide},
        {"C", "checkerboard", {'C'}, A::Checkerboard},
        {"L R", "left eye only / right eye only", {'L'}, A::LeftOnly},
        {"", "", {'R'}, A::RightOnly},
        {"E", "swap eyes", {'E'}, A::SwapEyes},
        {"O", "overlay on / off", {'O'}, A::Overlay},
        {"H F1", "this help on / off", {'H', keys::F1}, A::Help},
        {"Z", "reset the view", {'Z'}, A::Reset},
        {"P",
         "save a screenshot (viewer-NNNN.png in the working folder or --screenshot-dir)",
         {'P'},
         A::Screenshot},
        {"Esc", "quit", {keys::ESCAPE}, A::Quit},
    };
    return table;
}

std::optional<KeyBinding> bindingForKey(int key) {
    for (const Binding& b : bindings()) {
        const auto it = std::find(b.keys.begin(), b.keys.end(), key);
        if (it != b.keys.end()) {
            return KeyBinding{b.action, static_cast<int>(it - b.keys.begin())};
        }
    }
    return std::nullopt;
}

std::vector<std::pair<std::string_view, std::string_view>> keyBindings() {
    // A binding with no label shares the line above it ("[ ]": thinner, thicker).
    std::vector<std::pair<std::string_view, std::string_view>> lines;
    for (const Binding& b : bindings()) {
        if (!b.label.empty()) {
            lines.emplace_back(b.label, b.doc);
        }
    }
    return lines;
}

std::string keyHelpText() {
    std::string text = "Keys and mouse:\n";
    for (const auto& [key, what] : keyBindings()) {
        std::string k(key);
        k.resize(std::max<std::size_t>(k.size(), 18), ' ');
        text += "  " + k + "  " + std::string(what) + "\n";
    }
    return text;
}

}  // namespace slabcast::viewer
