#include "ViewerWindow.hpp"

// GL comes from GlApi (glcorearb.h); GLFW must not pull in the old GL/gl.h.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include "ConnectionMessages.hpp"
#include "GlApi.hpp"
#include "InteractionConstants.hpp"
#include "InteractionController.hpp"
#include "KeyHelp.hpp"
#include "LinkReadout.hpp"
#include "OverlayText.hpp"
#include "StereoPresenter.hpp"
#include "ViewerSession.hpp"
#include "slabcast/payload/ImageFileWriter.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::viewer {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

// Everything the GLFW callbacks reach through the window's user pointer.
struct WindowState {
    WindowOptions options;
    GLFWwindow* window = nullptr;
    bool stereoContext = false;
    StereoMode stereo = StereoMode::Anaglyph;
    AnaglyphMask mask = AnaglyphMask::RedCyan;
    bool swap = false;
    bool overlay = true;
    bool help = false;
    bool dirty = true;
    bool screenshotNow = false;
    InteractionController input;
    InteractionController::Drag drag = InteractionController::Drag::None;
    // The cursor as of the last motion event handled, not the pointer now: when a press is handled
    // late the pointer is already past motion still queued, whose deltas would be lost.
    bool cursorSeen = false;
    double lastX = 0;
    double lastY = 0;
    std::string status = "connecting";
    std::string lastError;
    int displayWidthPx = 512;
};

WindowState& stateOf(GLFWwindow* w) {
    return *static_cast<WindowState*>(glfwGetWindowUserPointer(w));
}

void setStereo(WindowState& s, StereoMode mode) {
    if (mode == StereoMode::QuadBuffer && !s.stereoContext) {
        std::cerr << "slabcast-view: quad-buffered stereo needs a stereo visual, which this display does not "
                     "offer; showing anaglyph instead\n";
        s.lastError = "no stereo visual: quad-buffer unavailable, anaglyph shown";
        mode = StereoMode::Anaglyph;
    }
    s.stereo = mode;
    s.dirty = true;
}

// KeyHelp's table numbers keys as GLFW does, without GLFW's header.
static_assert(keys::ESCAPE == GLFW_KEY_ESCAPE && keys::UP == GLFW_KEY_UP && keys::DOWN == GLFW_KEY_DOWN &&
              keys::F1 == GLFW_KEY_F1 && keys::KP_ADD == GLFW_KEY_KP_ADD &&
              keys::KP_SUBTRACT == GLFW_KEY_KP_SUBTRACT && keys::EQUAL == GLFW_KEY_EQUAL &&
              keys::MINUS == GLFW_KEY_MINUS && keys::LEFT_BRACKET == GLFW_KEY_LEFT_BRACKET &&
              keys::RIGHT_BRACKET == GLFW_KEY_RIGHT_BRACKET && 'A' == GLFW_KEY_A && 'Z' == GLFW_KEY_Z &&
              '0' == GLFW_KEY_0 && '9' == GLFW_KEY_9);

void onKey(GLFWwindow* w, int key, int /*scancode*/, int action, int mods) {
    if (action != GLFW_PRESS && action != GLFW_REPEAT) {
        return;
    }
    auto& s = stateOf(w);
    // What each key does is KeyHelp's table (the help shows the same table); this says how.
    const auto bound = bindingForKey(key);
    if (!bound) {
        return;
    }
    s.dirty = true;
    const double slabStep = (mods & GLFW_MOD_SHIFT) ? interaction::SLAB_FAST_STEPS : 1;
    switch (bound->action) {
        case KeyAction::Preset: {
            const auto& presets = proto::windowPresets();
            if (static_cast<std::size_t>(bound->index) < presets.size()) {
                s.input.preset(presets[static_cast<std::size_t>(bound->index)].name);
            }
            break;
        }
        case KeyAction::Quit:
            glfwSetWindowShouldClose(w, GLFW_TRUE);
            break;
        case KeyAction::CycleMode:
            s.input.cycleMode();
            break;
        case KeyAction::ParallaxUp:
            s.input.parallaxSteps(1);
            break;
        case KeyAction::ParallaxDown:
            s.input.parallaxSteps(-1);
            break;
        case KeyAction::SlabForward:
            s.input.slabSteps(slabStep);
            break;
        case KeyAction::SlabBack:
            s.input.slabSteps(-slabStep);
            break;
        case KeyAction::Thicker:
            s.input.thicknessSteps(1);
            break;
        case KeyAction::Thinner:
            s.input.thicknessSteps(-1);
            break;
        case KeyAction::Reset:
            s.input.reset(proto::View::defaults());
            break;
        case KeyAction::NextStereo: {
            const auto& modes = allStereoModes();
            auto it = std::find(modes.begin(), modes.end(), s.stereo);
            StereoMode next = it + 1 == modes.end() ? modes.front() : *(it + 1);
            if (next == StereoMode::QuadBuffer && !s.stereoContext) {
                next = modes[1];  // skip what the display cannot do
            }
            setStereo(s, next);
            break;
        }
        case KeyAction::QuadBuffer:
            setStereo(s, StereoMode::QuadBuffer);
            break;
        case KeyAction::Anaglyph:
            if (s.stereo == StereoMode::Anaglyph) {
                s.mask = s.mask == AnaglyphMask::RedCyan        ? AnaglyphMask::GreenMagenta
                         : s.mask == AnaglyphMask::GreenMagenta ? AnaglyphMask::AmberBlue
                                                                : AnaglyphMask::RedCyan;
            }
            setStereo(s, StereoMode::Anaglyph);
            break;
        case KeyAction::Interlaced:
            setStereo(s, s.stereo == StereoMode::RowInterlaced ? StereoMode::ColumnInterlaced
                                                               : StereoMode::RowInterlaced);
            break;
        case KeyAction::SideBySide:
            setStereo(s, s.stereo == StereoMode::SideBySide ? StereoMode::TopBottom : StereoMode::SideBySide);
            break;
        case KeyAction::Checkerboard:
            setStereo(s, StereoMode::Checkerboard);
            break;
        case KeyAction::LeftOnly:
            setStereo(s, StereoMode::LeftOnly);
            break;
        case KeyAction::RightOnly:
            setStereo(s, StereoMode::RightOnly);
            break;
        case KeyAction::SwapEyes:
            s.swap = !s.swap;
            break;
        case KeyAction::Overlay:
            s.overlay = !s.overlay;
            break;
        case KeyAction::Help:
            s.help = !s.help;
            break;
        case KeyAction::Screenshot:
            s.screenshotNow = true;
            break;
    }
}

void onMouseButton(GLFWwindow* w, int button, int action, int mods) {
    auto& s = stateOf(w);
    s.dirty = true;  // a drag that ends may settle the picture (see the screenshot sidecar)
    if (action == GLFW_RELEASE) {
        s.drag = InteractionController::Drag::None;
        return;
    }
    if (!s.cursorSeen) {
        glfwGetCursorPos(w, &s.lastX, &s.lastY);
    }
    using Drag = InteractionController::Drag;
    if (button == GLFW_MOUSE_BUTTON_LEFT) {
        s.drag = (mods & (GLFW_MOD_CONTROL | GLFW_MOD_ALT)) ? Drag::Rotate
                 : (mods & GLFW_MOD_SHIFT)                  ? Drag::Pan
                                                            : Drag::WindowLevel;
    } else if (button == GLFW_MOUSE_BUTTON_RIGHT) {
        s.drag = Drag::Pan;
    } else if (button == GLFW_MOUSE_BUTTON_MIDDLE) {
        s.drag = Drag::Zoom;
    }
}

void onCursor(GLFWwindow* w, double x, double y) {
    auto& s = stateOf(w);
    if (s.drag != InteractionController::Drag::None) {
        s.input.drag(s.drag, x - s.lastX, y - s.lastY);
    }
    s.cursorSeen = true;
    s.lastX = x;
    s.lastY = y;
}

void onScroll(GLFWwindow* w, double /*dx*/, double dy) {
    auto& s = stateOf(w);
    const bool shift =
        glfwGetKey(w, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS || glfwGetKey(w, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS;
    const bool ctrl = glfwGetKey(w, GLFW_KEY_LEFT_CONTROL) == GLFW_PRESS ||
                      glfwGetKey(w, GLFW_KEY_RIGHT_CONTROL) == GLFW_PRESS;
    if (ctrl) {
        s.input.zoomBy(std::pow(interaction::ZOOM_WHEEL_STEP, dy));
    } else if (shift) {
        s.input.thicknessSteps(dy);
    } else {
        s.input.slabSteps(dy);
    }
}

std::string fixed(double v, int digits) {
    char b[32];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return b;
}

// The quality setting that made the shown pair (its header's step of hello's quality_ladder) and that
// setting's measured mean error against the float64 reference.
std::string qualityText(const proto::FrameHeader& h, const nlohmann::json& hello) {
    if (h.setting == proto::FRAME_SETTING_UNMEASURED) {
        return " (fixed setting, error not measured)";
    }
    const auto ladder = hello.find("quality_ladder");
    std::string name = "step " + std::to_string(h.setting);
    if (ladder != hello.end() && ladder->is_array() && h.setting < ladder->size()) {
        name = (*ladder)[h.setting].value("setting", name);
    }
    if (h.setting == 0) {
        return " " + name + " (accurate)";
    }
    return " " + name + " (~" + fixed(h.errorCentiCounts / 100.0, 2) + " counts off)";
}

std::string overlayText(const WindowState& s, const ViewerSession& session, double pairsPerS,
                        const std::optional<double>& latencyMs, const std::optional<ShownPair>& shown,
                        const std::string& link) {
    const auto& v = session.view();
    std::ostringstream t;
    t << "W/L " << fixed(v.window.width, 0) << "/" << fixed(v.window.level, 0) << "   slab "
      << fixed(v.slab.centerMm, 1) << " mm   thickness "
      << (v.slab.thicknessMm ? fixed(*v.slab.thicknessMm, 1) + " mm" : std::string("1 slice")) << "   "
      << proto::projectionModeName(v.mode) << "\n";
    t << "parallax " << fixed(v.stereo.parallaxDeg, 2) << " deg   zoom " << fixed(v.zoom, 2) << "   "
      << stereoModeName(s.stereo)
      << (s.stereo == StereoMode::Anaglyph ? " " + std::string(anaglyphMaskName(s.mask)) : "")
      << (s.swap ? " (eyes swapped)" : "") << "\n";
    t << fixed(pairsPerS, 0) << " pairs/s   latency "
      << (latencyMs ? fixed(*latencyMs, 0) + " ms" : std::string("-"));
    if (shown) {
        t << "   " << shown->header.width << "x" << shown->header.height << " "
          << proto::encodingName(shown->header.encoding)
          << (shown->header.isFinal() ? " final" : " interactive")
          << qualityText(shown->header, session.hello());
    }
    if (const auto first = session.firstPairMs()) {
        t << "   first pair " << fixed(*first, 0) << " ms";
    }
    if (!link.empty()) {
        t << "\n" << link;
    }
    t << "\n" << s.status;
    if (!s.lastError.empty()) {
        t << "\n" << s.lastError;
    }
    if (s.help) {
        t << "\n\n" << keyHelpText();
    }
    return t.str();
}

proto::Result<void> saveScreenshot(const GlApi& gl, const WindowState& s, int fbW, int fbH,
                                   const std::string& path, const json& sidecar) {
    std::vector<unsigned char> rgb(static_cast<std::size_t>(fbW) * fbH * 3);
    gl.ReadBuffer(s.stereoContext ? GL_BACK_LEFT : GL_BACK);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.ReadPixels(0, 0, fbW, fbH, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
    std::vector<unsigned char> flipped(rgb.size());
    const std::size_t row = static_cast<std::size_t>(fbW) * 3;
    for (int y = 0; y < fbH; ++y) {
        std::copy_n(rgb.data() + static_cast<std::size_t>(fbH - 1 - y) * row, row, flipped.data() + y * row);
    }
    if (auto r = payload::writeImageFile(path, {fbW, fbH, 3, 8, flipped.data()}); !r) {
        return r;
    }
    if (sidecar.is_null()) {
        return {};
    }
    // The JSON comes last and whole: a reader that sees it can read the PNG.
    const std::string jsonPath = path.substr(0, path.size() - 4) + ".json";
    {
        std::ofstream out(jsonPath + ".part");
        out << sidecar.dump(2) << "\n";
    }
    std::error_code ec;
    std::filesystem::rename(jsonPath + ".part", jsonPath, ec);
    if (ec) {
        return proto::makeError(proto::ErrorCode::IoError, "rename " + jsonPath + ": " + ec.message());
    }
    return {};
}

// The window's life between its creation and its destruction; returns the exit code.
int runInWindow(GLFWwindow* window, const GlApi* gl, const WindowOptions& options) {
    int code = 0;
    WindowState s;
    s.options = options;
    s.window = window;
    GLboolean stereo = GL_FALSE;
    gl->GetBooleanv(GL_STEREO, &stereo);
    s.stereoContext = stereo == GL_TRUE;
    s.mask = options.mask;
    s.swap = options.swapEyes;
    s.overlay = options.overlay;
    setStereo(s, options.stereo);
    std::cerr << "slabcast-view: OpenGL " << reinterpret_cast<const char*>(gl->GetString(GL_VERSION))
              << " on " << reinterpret_cast<const char*>(gl->GetString(GL_RENDERER))
              << (s.stereoContext ? ", stereo visual (quad-buffered)" : ", no stereo visual") << "\n";

    auto presenter = StereoPresenter::create(*gl);
    auto overlay = OverlayText::create(*gl, 14);
    if (!presenter || !overlay) {
        std::cerr << "slabcast-view: " << (!presenter ? presenter.error().message : overlay.error().message)
                  << "\n";
        return 1;
    }
    if (!overlay.value()->available()) {
        std::cerr << "slabcast-view: no font for the overlay (install fonts-dejavu-core); the window "
                     "title shows it\n";
    }
    glfwSetWindowUserPointer(window, &s);
    glfwSetKeyCallback(window, onKey);
    glfwSetMouseButtonCallback(window, onMouseButton);
    glfwSetCursorPosCallback(window, onCursor);
    glfwSetScrollCallback(window, onScroll);
    glfwSetFramebufferSizeCallback(window, [](GLFWwindow* w, int, int) { stateOf(w).dirty = true; });

    ViewerSession::Config config;
    config.volumeId = options.volumeId;
    if (auto r = proto::applyViewPatch(config.view, options.view); !r) {
        std::cerr << "slabcast-view: --view: " << r.error().message << "\n";
        return 2;
    }
    config.settings = options.settings;
    StreamClient client(options.client);
    ViewerSession session(config, [&client](std::string text) { client.sendText(std::move(text)); });
    if (auto r = client.start([] { glfwPostEmptyEvent(); }); !r) {
        std::cerr << "slabcast-view: " << r.error().message << "\n";
        return 1;
    }

    std::optional<ShownPair> shown;
    std::optional<double> latencyMs;
    std::deque<Clock::time_point> shownTimes;
    Clock::time_point lastSend{};
    int screenshots = 0;
    uint32_t lastShotFrame = 0;
    std::string lastShotComposition;
    bool lastShotSettled = false;
    std::string lastTitle;
    if (!options.screenshotDir.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(options.screenshotDir, ec);
    }
    while (!glfwWindowShouldClose(window)) {
        glfwWaitEventsTimeout(s.input.pending() ? 0.008 : 0.25);
        for (const auto& event : client.takeEvents()) {
            switch (event.kind) {
                case StreamClient::Event::Kind::Connected:
                    session.onConnected();
                    s.status = "connected to " + options.client.address.host;
                    s.lastError.clear();
                    break;
                case StreamClient::Event::Kind::Text:
                    session.onText(event.text);
                    if (session.opened()) {
                        s.status = "volume " + session.volumeId() + " (" +
                                   session.hello().value("backend", "") + ")";
                    }
                    if (auto e = session.takeLastError()) {
                        s.lastError = "server: " + *e;
                        std::cerr << "slabcast-view: server error: " << *e << "\n";
                    }
                    break;
                case StreamClient::Event::Kind::Disconnected:
                case StreamClient::Event::Kind::Failed: {
                    const std::string why = describeConnectionFailure(event.text, options.client);
                    s.status = "disconnected; reconnecting in " +
                               fixed(static_cast<double>(client.currentBackoff().count()) / 1000.0, 1) + " s";
                    if (why != s.lastError) {
                        std::cerr << "slabcast-view: " << why << "; reconnecting with back-off\n";
                    }
                    s.lastError = why;
                    break;
                }
            }
            s.dirty = true;
        }
        if (session.fatalError()) {
            std::cerr << "slabcast-view: " << session.fatalError()->message << "\n";
            code = 1;
            break;
        }
        if (auto message = client.takeLatestPair()) {
            auto pair = session.decodePair(*message);
            if (!pair) {
                s.lastError = "bad pair: " + pair.error().message;
            } else {
                presenter.value()->upload(pair->images);
                if (pair->latencyMs) {
                    latencyMs = pair->latencyMs;
                }
                shown = std::move(pair.value());
                shownTimes.push_back(Clock::now());
            }
            s.dirty = true;
        }
        const auto now = Clock::now();
        while (!shownTimes.empty() && now - shownTimes.front() > std::chrono::seconds(1)) {
            shownTimes.pop_front();
        }
        // One command per 8 ms at most: a fast drag is coalesced here, never queued.
        if (s.input.pending() && session.opened() && now - lastSend >= std::chrono::milliseconds(8)) {
            auto command = s.input.take();
            if (auto r = session.changeView(command->patch, command->preset); !r) {
                s.lastError = r.error().message;
            }
            lastSend = now;
            s.dirty = true;
        }
        s.input.setContext(session.view(), session.volumeInfo(), s.displayWidthPx);

        int fbW = 0;
        int fbH = 0;
        glfwGetFramebufferSize(window, &fbW, &fbH);
        if (shown) {
            s.displayWidthPx =
                std::max(1, std::min(fbW, fbH * static_cast<int>(shown->header.width) /
                                              std::max(1, static_cast<int>(shown->header.height))));
        }
        session.pollStats(now);
        // The quality this session asked for: its settings', else the server's default.
        const auto qualityIn = [](const json& o) {
            return o.is_object() && o.contains("jpeg_quality") && o["jpeg_quality"].is_number_integer()
                       ? o["jpeg_quality"].get<int>()
                       : 0;
        };
        const int asked = qualityIn(options.settings);
        const int jpegQuality =
            asked > 0
                ? asked
                : (session.hello().is_object() ? qualityIn(session.hello().value("defaults", json())) : 0);
        const std::string text =
            overlayText(s, session, static_cast<double>(shownTimes.size()), latencyMs, shown,
                        linkReadoutText(session.link(), session.received(now), jpegQuality));
        // Without a font for the overlay, its first line goes to the title.
        const std::string title =
            "slabcast-view: " + s.status +
            (overlay.value()->available() ? "" : " | " + text.substr(0, text.find('\n')));
        if (title != lastTitle) {
            glfwSetWindowTitle(window, title.c_str());
            lastTitle = title;
        }
        if (!s.dirty && !s.screenshotNow) {
            continue;
        }
        s.dirty = false;
        presenter.value()->draw(s.stereo, s.swap, s.mask, fbW, fbH, s.stereoContext);
        if (s.overlay || s.help) {
            overlay.value()->setText(text);
            overlay.value()->draw(fbW, fbH);
        }
        const std::string composition = std::string(stereoModeName(s.stereo)) + "/" +
                                        std::string(anaglyphMaskName(s.mask)) + (s.swap ? "/swapped" : "");
        // Settled: the picture is the final pair for the newest command sent, no input is waiting and
        // no drag is under way, so session.view() is the view the picture shows. A final pair that
        // arrives mid-drag (the reader paused) is not settled; the one that answers the whole drag is.
        const bool settled = shown && shown->header.isFinal() && shown->header.seq == session.lastSeq() &&
                             !s.input.pending() && s.drag == InteractionController::Drag::None;
        const bool automatic = !options.screenshotDir.empty() && shown && shown->header.isFinal() &&
                               (shown->header.frameId != lastShotFrame ||
                                composition != lastShotComposition || (settled && !lastShotSettled));
        if (automatic || s.screenshotNow) {
            char name[32];
            std::snprintf(name, sizeof name, "%s-%04d.png", automatic ? "screen" : "viewer", ++screenshots);
            const auto dir = options.screenshotDir.empty() ? std::filesystem::path(".")
                                                           : std::filesystem::path(options.screenshotDir);
            json sidecar;
            if (shown) {
                sidecar = {{"stereo", stereoModeName(s.stereo)},
                           {"mask", anaglyphMaskName(s.mask)},
                           {"swap", s.swap},
                           {"quad_buffer", s.stereoContext},
                           {"seq", shown->header.seq},
                           {"view_seq", session.lastSeq()},
                           {"settled", settled},
                           {"frame_id", shown->header.frameId},
                           {"final", shown->header.isFinal()},
                           {"setting", shown->header.setting},
                           {"error_counts", shown->header.errorCentiCounts / 100.0},
                           {"width", fbW},
                           {"height", fbH},
                           {"view", proto::viewToJson(session.view())}};
            }
            if (auto r = saveScreenshot(*gl, s, fbW, fbH, (dir / name).string(), sidecar); !r) {
                std::cerr << "slabcast-view: screenshot: " << r.error().message << "\n";
            } else if (s.screenshotNow) {
                std::cerr << "slabcast-view: saved " << (dir / name).string() << "\n";
            }
            if (shown) {
                lastShotFrame = shown->header.frameId;
            }
            lastShotComposition = composition;
            lastShotSettled = settled;
            s.screenshotNow = false;
        }
        glfwSwapBuffers(window);
    }
    glfwSetWindowUserPointer(window, nullptr);
    return code;
}

}  // namespace

int runWindow(const WindowOptions& options) {
    glfwSetErrorCallback([](int code, const char* text) {
        std::cerr << "slabcast-view: GLFW " << code << ": " << text << "\n";
    });
    if (!glfwInit()) {
        std::cerr << "slabcast-view: no display to open a window on (is DISPLAY set?); use --snapshot DIR "
                     "to save pairs without one\n";
        return 1;
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_STEREO, GLFW_TRUE);
    // A stereo visual first (quad-buffered shutter glasses); most displays offer none.
    glfwSetErrorCallback(nullptr);
    GLFWwindow* window = glfwCreateWindow(options.width, options.height, "slabcast-view", nullptr, nullptr);
    glfwSetErrorCallback([](int code, const char* text) {
        std::cerr << "slabcast-view: GLFW " << code << ": " << text << "\n";
    });
    if (!window) {
        glfwWindowHint(GLFW_STEREO, GLFW_FALSE);
        window = glfwCreateWindow(options.width, options.height, "slabcast-view", nullptr, nullptr);
    }
    if (!window) {
        std::cerr << "slabcast-view: cannot create an OpenGL 3.3 core window\n";
        glfwTerminate();
        return 1;
    }
    glfwMakeContextCurrent(window);
    glfwSwapInterval(1);
    auto gl = GlApi::load();
    if (!gl) {
        std::cerr << "slabcast-view: " << gl.error().message << "\n";
        glfwDestroyWindow(window);
        glfwTerminate();
        return 1;
    }
    const int code = runInWindow(window, &gl.value(), options);
    glfwDestroyWindow(window);
    glfwTerminate();
    return code;
}

}  // namespace slabcast::viewer
