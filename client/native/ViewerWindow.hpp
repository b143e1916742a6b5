#pragma once
// The windowed viewer: a GLFW window with an OpenGL 3.3 core context (a stereo visual when the display
// offers one), the StreamClient on its own thread and everything else on the main thread: input to
// InteractionController, commands through ViewerSession, the newest pair to StereoPresenter, the
// overlay. runWindow() (WindowOptions.hpp) is its entry point.

#include "WindowOptions.hpp"
