#pragma once
// What slabcast-view's command line sets for the windowed viewer. Plain data.

#include <string>

#include <nlohmann/json.hpp>

#include "StereoMode.hpp"
#include "StreamClient.hpp"

namespace slabcast::viewer {

struct WindowOptions {
    StreamClient::Options client;
    std::string volumeId;
    nlohmann::json view = nlohmann::json::object();  // a partial view for the first open
    nlohmann::json settings;                         // settings message body, or null
    StereoMode stereo = StereoMode::Anaglyph;
    AnaglyphMask mask = AnaglyphMask::RedCyan;
    bool swapEyes = false;
    bool overlay = true;
    int width = 1024;
    int height = 768;
    // When set: after every redraw that shows a new final pair or a new composition, the framebuffer
    // goes to DIR/screen-NNNN.png with DIR/screen-NNNN.json (mode, seq, view) beside it (tests).
    std::string screenshotDir;
};

// Runs the window until it is closed; see ViewerCommand.hpp for the exit codes.
int runWindow(const WindowOptions& options);

}  // namespace slabcast::viewer
