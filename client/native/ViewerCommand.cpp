#include "ViewerCommand.hpp"

#include <fstream>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>

#include "KeyHelp.hpp"
#include "SnapshotRunner.hpp"
#include "StereoMode.hpp"
#include "WindowOptions.hpp"
#include "slabcast/connection/ClientContext.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/SettingsSchema.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::viewer {

using nlohmann::json;

namespace {

// A --view value: JSON text, or @FILE.
proto::Result<json> readViewArgument(const std::string& value) {
    std::string text = value;
    if (!value.empty() && value.front() == '@') {
        std::ifstream in(value.substr(1));
        if (!in) {
            return proto::makeError(proto::ErrorCode::NotFound, "--view " + value + ": cannot read the file");
        }
        std::stringstream s;
        s << in.rdbuf();
        text = s.str();
    }
    try {
        json patch = json::parse(text);
        if (!patch.is_object()) {
            return proto::makeError(proto::ErrorCode::BadField, "--view must be a JSON object, got " + text);
        }
        // Checked here so a typo fails at once, not after connecting.
        proto::View check = proto::View::defaults();
        if (auto r = proto::applyViewPatch(check, patch); !r) {
            return proto::makeError(r.error().code, "--view: " + r.error().message);
        }
        return patch;
    } catch (const json::exception& e) {
        return proto::makeError(proto::ErrorCode::BadJson, "--view is not JSON: " + std::string(e.what()));
    }
}

}  // namespace

int runViewerCommand(int argc, char** argv) {
    CLI::App app{
        "slabcast-view: shows slabcast-server's stereo pairs in a window, or saves them (--snapshot)"};
    std::string url;
    std::string token;
    std::string volume;
    std::vector<std::string> views;
    std::string encoding;
    std::string interactiveEncoding;
    int jpegQuality = 0;
    bool noInteractive = false;
    std::string snapshotDir;
    int count = 0;
    double timeoutS = 60;
    std::string stereo = "anaglyph";
    std::string mask = "red-cyan";
    bool swapEyes = false;
    bool noOverlay = false;
    bool insecure = false;
    int width = 1024;
    int height = 768;
    std::string screenshotDir;

    app.add_option("url", url, "Server address: ws://HOST:PORT or wss://HOST:PORT")->required();
    app.add_option("--token", token, "Token the server requires (sent as the subprotocol slabcast.token.T)");
    app.add_option("--volume", volume, "Catalogue id to open (default: the first in the server's catalogue)");
    app.add_option(
        "--view", views,
        "Partial view JSON, or @FILE (repeatable: with --snapshot, pair i is of the views up to i)");
    // The choices and ranges are messages.json's settings fields (proto/SettingsSchema.hpp).
    const proto::SettingSpec& quality = proto::settingSpec("jpeg_quality");
    app.add_option("--encoding", encoding, "Ask for this encoding of final pairs")
        ->check(CLI::IsMember(proto::settingSpec("encoding").names));
    app.add_option("--interactive-encoding", interactiveEncoding,
                   "Ask for this encoding of interactive pairs (h264: the video stream)")
        ->check(CLI::IsMember(proto::settingSpec("interactive_encoding").names));
    app.add_option("--jpeg-quality", jpegQuality, "JPEG quality to ask for")
        ->check(CLI::Range(static_cast<int>(quality.min), static_cast<int>(quality.max)));
    app.add_flag("--no-interactive", noInteractive, "Ask for final-quality pairs only");
    app.add_option("--snapshot", snapshotDir,
                   "No window: save pairs as DIR/pair-NNNN-left.png and -right.png");
    app.add_option("--count", count,
                   "With --snapshot: how many final pairs (default: one per --view, at least 1)")
        ->check(CLI::Range(1, 100000));
    app.add_option("--timeout", timeoutS, "With --snapshot: give up after this many seconds")
        ->check(CLI::Range(0.1, 86400.0));
    std::string modes;
    for (auto m : allStereoModes()) {
        modes += (modes.empty() ? "" : ", ") + std::string(stereoModeName(m));
    }
    app.add_option("--stereo", stereo, "Stereo mode: " + modes)->check([](const std::string& s) {
        return stereoModeFromName(s) ? std::string() : "unknown stereo mode " + s;
    });
    app.add_option("--anaglyph-mask", mask, "Anaglyph colours: red-cyan, green-magenta, amber-blue")
        ->check(CLI::IsMember({"red-cyan", "green-magenta", "amber-blue"}));
    app.add_flag("--swap-eyes", swapEyes, "Show the left image to the right eye and back");
    app.add_flag("--no-overlay", noOverlay, "Start with the overlay off");
    app.add_option("--width", width, "Window width")->check(CLI::Range(64, 16384));
    app.add_option("--height", height, "Window height")->check(CLI::Range(64, 16384));
    app.add_option("--screenshot-dir", screenshotDir,
                   "Save the window after each new final pair or composition as DIR/screen-NNNN.png (tests)");
    app.add_flag("--insecure", insecure, "wss: accept a self-signed certificate");
    app.footer(keyHelpText());
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    auto usageError = [&](const std::string& message) {
        std::cerr << "slabcast-view: " << message
                  << "\nUsage: slabcast-view ws://HOST:PORT [OPTIONS]; see --help\n";
        return 2;
    };
    auto address = parseServerAddress(url);
    if (!address) {
        return usageError(address.error().message);
    }
    std::vector<json> patches;
    for (const auto& v : views) {
        auto patch = readViewArgument(v);
        if (!patch) {
            return usageError(patch.error().message);
        }
        patches.push_back(patch.value());
    }
    // The viewer decodes every lossless encoding (payload::ImageDecoder): on a slow link its finals
    // may come as jpeg_ls, smaller than zstd_delta (SessionSlots::SLOW_LINK_BYTES_PER_S).
    json settings = {{"slow_link_encoding", "jpeg_ls"}};
    if (!encoding.empty()) {
        settings["encoding"] = encoding;
    }
    if (!interactiveEncoding.empty()) {
        settings["interactive_encoding"] = interactiveEncoding;
    }
    if (jpegQuality > 0) {
        settings["jpeg_quality"] = jpegQuality;
    }
    if (noInteractive) {
        settings["interactive"] = false;
    }
    StreamClient::Options clientOptions;
    clientOptions.address = address.value();
    if (!volume.empty()) {
        clientOptions.address.path = pathWithVolume(clientOptions.address.path, volume);
    }
    clientOptions.token = token;
    clientOptions.allowSelfSigned = insecure;
    connection::ClientContext::logErrorsOnly([](int, const char* line) { std::cerr << "lws: " << line; });

    if (!snapshotDir.empty()) {
        SnapshotOptions o;
        o.client = clientOptions;
        o.volumeId = volume;
        o.views = patches;
        o.settings = settings;
        o.directory = snapshotDir;
        o.count = count > 0 ? count : std::max<int>(1, static_cast<int>(patches.size()));
        o.timeout = std::chrono::milliseconds(static_cast<int64_t>(timeoutS * 1000));
        return runSnapshot(o);
    }
    WindowOptions w;
    w.client = clientOptions;
    w.volumeId = volume;
    for (const auto& p : patches) {
        w.view.merge_patch(p);
    }
    w.settings = settings.empty() ? json() : settings;
    w.stereo = *stereoModeFromName(stereo);
    w.mask = *anaglyphMaskFromName(mask);
    w.swapEyes = swapEyes;
    w.overlay = !noOverlay;
    w.width = width;
    w.height = height;
    w.screenshotDir = screenshotDir;
    return runWindow(w);
}

}  // namespace slabcast::viewer
