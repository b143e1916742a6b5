// Built instead of the window when GLFW is missing at configure time: only --snapshot works.
#include <iostream>

#include "WindowOptions.hpp"

namespace slabcast::viewer {

int runWindow(const WindowOptions&) {
    std::cerr << "slabcast-view: this build has no window (GLFW was not found when it was configured); "
                 "use --snapshot DIR, or install libglfw3-dev and rebuild\n";
    return 1;
}

}  // namespace slabcast::viewer
