#pragma once
// The viewer's mouse and key bindings as text: printed by --help and drawn by the help key (H, F1).
// One list, so the two cannot disagree with ViewerWindow's handlers. Pure; any thread.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace slabcast::viewer {

// {"key or gesture", "what it does"}, in the order they are shown.
const std::vector<std::pair<std::string_view, std::string_view>>& keyBindings();
std::string keyHelpText();

}  // namespace slabcast::viewer
