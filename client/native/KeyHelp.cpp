#include "KeyHelp.hpp"

namespace slabcast::viewer {

const std::vector<std::pair<std::string_view, std::string_view>>& keyBindings() {
    static const std::vector<std::pair<std::string_view, std::string_view>> bindings = {
        {"left drag", "window/level: right = wider, down = higher level"},
        {"ctrl + left drag", "rotate (x: up/down, y: left/right)"},
        {"right drag", "pan"},
        {"middle drag", "zoom (up = in)"},
        {"wheel", "slab position (one slice a notch)"},
        {"shift + wheel", "slab thickness"},
        {"ctrl + wheel", "zoom"},
        {"[ ]", "slab thinner / thicker"},
        {"Up Down", "slab position"},
        {"M", "projection mode: mip, minip, mean"},
        {"1..9, 0", "window presets (lung, mediastinum, bone, ...)"},
        {"+ -", "parallax up / down"},
        {"S", "next stereo mode"},
        {"Q", "quad-buffered stereo (when the display has a stereo visual)"},
        {"A", "anaglyph; again: next colour mask (red-cyan, green-magenta, amber-blue)"},
        {"I", "row-interlaced; again: column-interlaced"},
        {"B", "side-by-side; again: top-bottom"},
        {"C", "checkerboard"},
        {"L R", "left eye only / right eye only"},
        {"E", "swap eyes"},
        {"O", "overlay on / off"},
        {"H F1", "this help on / off"},
        {"Z", "reset the view"},
        {"P", "save a screenshot (viewer-NNNN.png in the working folder or --screenshot-dir)"},
        {"Esc", "quit"},
    };
    return bindings;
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
