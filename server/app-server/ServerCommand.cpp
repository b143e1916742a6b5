#include "ServerCommand.hpp"

#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include <libwebsockets.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "access/AuditLog.hpp"
#include "access/TokenTable.hpp"
#include "net/StreamServer.hpp"
#include "render/Backends.hpp"
#include "render/RendererFactory.hpp"
#include "render/gl/EglContext.hpp"
#include "session/Catalog.hpp"
#include "session/FaultInjection.hpp"
#include "session/RenderService.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/SettingsSchema.hpp"

namespace slabcast::server {

namespace {

constexpr const char* SERVER_VERSION = "0.1.0";

// Where each render worker renders: an EGL device index (-1: the first that works, or surfaceless)
// and the device's label for /metrics (empty: the renderer's name).
struct WorkerPlacement {
    std::vector<int> eglDevices;
    std::vector<std::string> labels;
};

// --devices all|auto|LIST and --render-workers N. auto: one worker per EGL device that is not a
// software one (none, as with Mesa alone: one worker on the default context); all: one per EGL
// device; LIST: the devices named, e.g. "0,2". N workers (0: one per device) take the devices in turn.
proto::Result<WorkerPlacement> placeWorkers(const std::string& devices, int renderWorkers, bool gl) {
    std::vector<render::gl::EglDeviceInfo> listed;
    if (gl || devices != "auto") {
        auto found = render::gl::listEglDevices();
        if (!found) {
            spdlog::info("EGL devices: none listed ({})", found.error().message);
        } else {
            for (const auto& d : found.value()) {
                spdlog::info("EGL device {}: {}{}", d.index, d.name, d.software ? " (software)" : "");
            }
            listed = std::move(found.value());
        }
    }
    std::vector<render::gl::EglDeviceInfo> chosen;
    if (devices == "all") {
        chosen = listed;
        if (chosen.empty()) {
            return proto::makeError(proto::ErrorCode::OutOfRange, "--devices all: no EGL device is listed");
        }
    } else if (devices == "auto") {
        for (const auto& d : listed) {
            if (!d.software) {
                chosen.push_back(d);
            }
        }
    } else {
        std::stringstream list(devices);
        std::string item;
        while (std::getline(list, item, ',')) {
            char* end = nullptr;
            const long index = std::strtol(item.c_str(), &end, 10);
            if (item.empty() || *end != '\0' || index < 0 || index >= static_cast<long>(listed.size())) {
                return proto::makeError(proto::ErrorCode::OutOfRange,
                                        "--devices must be all, auto or EGL device indices below " +
                                            std::to_string(listed.size()) + " (e.g. 0,1), got '" + devices +
                                            "'");
            }
            chosen.push_back(listed[static_cast<std::size_t>(index)]);
        }
    }
    if (!gl && !chosen.empty() && devices != "auto") {
        return proto::makeError(proto::ErrorCode::OutOfRange, "--devices " + devices + " needs --backend gl");
    }
    WorkerPlacement placement;
    const int workers = renderWorkers > 0 ? renderWorkers : std::max<int>(1, static_cast<int>(chosen.size()));
    for (int i = 0; i < workers; ++i) {
        if (!gl || chosen.empty()) {
            placement.eglDevices.push_back(-1);
            placement.labels.emplace_back();
        } else {
            const auto& d = chosen[static_cast<std::size_t>(i) % chosen.size()];
            placement.eglDevices.push_back(d.index);
            placement.labels.push_back("egl" + std::to_string(d.index) + " " + d.name);
        }
    }
    return placement;
}

// "--max-sessions" for "max_sessions": the options are named as the schema's fields.
std::string optionName(std::string_view field) {
    std::string name = "--" + std::string(field);
    std::replace(name.begin(), name.end(), '_', '-');
    return name;
}

// A settings field's range or choices, as messages.json gives them.
CLI::Validator settingCheck(const char* field) {
    const auto& spec = proto::settingSpec(field);
    if (!spec.names.empty()) {
        return CLI::IsMember(spec.names);
    }
    if (!spec.allowedIntegers.empty()) {
        return CLI::IsMember(spec.allowedIntegers);
    }
    if (spec.type == "integer") {
        return CLI::Range(static_cast<int>(spec.min), static_cast<int>(spec.max));
    }
    return CLI::Range(spec.min, spec.max);
}

bool isLoopback(const std::string& address) {
    return address == "127.0.0.1" || address == "::1" || address == "localhost";
}

}  // namespace

int runServerCommand(int argc, char** argv) {
    CLI::App app{"slabcast-server: streams stereo thick-slab projections of CT volumes over websockets"};
    std::vector<std::string> volumes;
    std::string catalogDir;
    net::ServerConfig config;
    config.serverVersion = SERVER_VERSION;
#ifdef SLABCAST_DEFAULT_WEB_ROOT  // the browser client assembled in the build tree
                                  // (client/web/CMakeLists.txt)
    // Only a root that holds the page: configuring writes js/interaction.js there before the
    // slabcast-web target has copied the rest, and a partial build must not serve a root without it.
    config.webRoot =
        std::filesystem::is_regular_file(std::filesystem::path(SLABCAST_DEFAULT_WEB_ROOT) / "index.html")
            ? SLABCAST_DEFAULT_WEB_ROOT
            : "";
#endif
    std::string backend{render::AUTO_BACKEND};
    std::string glApi = "auto";
    std::string token;
    bool allowNoToken = false;
    std::string auditLogPath;
    std::string logLevel = "info";
    // The settings' defaults and ranges are messages.json's (proto/SettingsSchema.hpp), as
    // StreamSettings::serverDefaults() holds them; config.defaults starts as that.
    std::string finalEncoding{proto::encodingName(config.defaults.finalEncoding)};
    std::string interactiveEncoding{proto::encodingName(config.defaults.interactiveEncoding)};
    bool noInteractive = false;
    std::string devices = "auto";
    int renderWorkers = 0;
    bool preload = false;
    double residentMb = 0;
    render::RendererTuning tuning;
    std::string qualityLadderFile;
    // 0 and -1: none (33 ms, 30 pairs/s, is the schema's default: server/app-bench/README.md, "Defaults").
    double interactiveTargetMs = config.defaults.interactiveTargetMs.value_or(0);
    double maxErrorCounts = config.defaults.maxErrorCounts.value_or(-1);
    std::map<std::string, double> limits;  // by messages.json name
    for (const auto& f : net::limitFields()) {
        limits[f.name] = f.get(config);
    }

    app.add_option("--volume", volumes,
                   "A volume to serve: phantom, phantom:NXxNYxNZ, a NIfTI/NRRD file or a "
                   "DICOM folder (repeatable; default: phantom)");
    app.add_option("--catalog", catalogDir, "Also serve every loadable volume in this folder");
    app.add_option("--port", config.port, "TCP port (0: any free port; the readiness line says which)")
        ->check(CLI::Range(0, 65535));
    app.add_option("--bind", config.bindAddress, "Address to listen on");
    app.add_option("--backend", backend, "Renderer:" + render::specHelp(render::BACKENDS))
        ->check(CLI::IsMember(render::backendNames()))
        ->capture_default_str();
    app.add_option("--gl", glApi, "GL API:" + render::specHelp(render::GL_APIS))
        ->check(CLI::IsMember(render::glApiNames()))
        ->capture_default_str();
    app.add_option("--devices", devices,
                   "EGL devices for gl render workers: auto (every GPU; else one worker on the default "
                   "context), all (every EGL device, software ones too) or indices, e.g. 0,1")
        ->capture_default_str();
    app.add_option("--render-workers", renderWorkers,
                   "Render workers (0: one per device); more than the devices share them in turn")
        ->check(CLI::Range(0, 64));
    app.add_flag("--preload", preload, "Load every catalogue volume at start, not on its first open");
    app.add_option("--resident-mb", residentMb,
                   "Bound on the host memory of loaded volumes, MiB (0: none); the least recently used "
                   "volume no session has open is dropped")
        ->check(CLI::Range(0.0, 1e9));
    app.add_option("--token", token,
                   "Token clients must present (?token=, Authorization: Bearer or subprotocol "
                   "slabcast.token.T); its name is 'default'");
    app.add_option("--token-file", config.tokenFile,
                   "Named tokens, a NAME:TOKEN a line (a bare TOKEN is named 'default'; # comments); "
                   "others may not read it; re-read on SIGHUP")
        ->check(CLI::ExistingFile);
    app.add_option("--audit-log", auditLogPath,
                   "Append a JSON line per connect, open, open_failed, close and token_reload to this file "
                   "(reopened on SIGHUP); sessions are refused while it cannot be written");
    app.add_flag(
        "--trust-proxy", config.trustProxy,
        "Audit lines name X-Forwarded-For's first hop (behind a proxy that sets it), not the socket's peer");
    app.add_flag("--allow-no-token", allowNoToken, "Serve a non-loopback address without a token");
    app.add_option("--allow-origin", config.allowedOrigins,
                   "Allowed browser Origin (repeatable; default: any)");
    app.add_option("--tls-cert", config.tlsCertPath,
                   "TLS certificate (PEM); with --tls-key, serves wss/https")
        ->check(CLI::ExistingFile);
    app.add_option("--tls-key", config.tlsKeyPath, "TLS private key (PEM)")->check(CLI::ExistingFile);
    app.add_option("--web-root", config.webRoot, "Serve the browser client's files from this folder at /")
        ->check(CLI::ExistingDirectory);
    for (const auto& f : net::limitFields()) {
        app.add_option(optionName(f.name), limits[f.name], proto::limitSpec(f.name).doc)
            ->type_name("NUMBER")
            ->capture_default_str();
    }
    app.add_option("--encoding", finalEncoding, "Default encoding of final pairs")
        ->check(CLI::IsMember(proto::settingSpec("encoding").names));
    // Not h264: a session gets it only when its client asks for it (an old client cannot decode it).
    std::vector<std::string> interactiveEncodings = proto::settingSpec("interactive_encoding").names;
    std::erase(interactiveEncodings, std::string(proto::encodingName(proto::Encoding::H264)));
    app.add_option("--interactive-encoding", interactiveEncoding,
                   "Default encoding of interactive pairs (h264 only for clients that ask for it)")
        ->check(CLI::IsMember(interactiveEncodings));
    app.add_option("--jpeg-quality", config.defaults.jpegQuality, "Default JPEG quality")
        ->check(settingCheck("jpeg_quality"));
    app.add_option("--interactive-scale", config.defaults.interactiveScale,
                   "Default downscale of interactive pairs (1, 2 or 4; 2 measured best)")
        ->check(settingCheck("interactive_scale"));
    app.add_flag("--no-interactive", noInteractive, "Send only final-quality pairs by default");
    app.add_option("--interactive-plane-step", config.defaults.interactivePlaneStep,
                   "Default plane step of interactive pairs (every k-th plane), without a target")
        ->check(settingCheck("interactive_plane_step"));
    app.add_option("--interactive-refine-counts", config.defaults.interactiveRefineCounts,
                   "Default refinement of interactive pairs, without a target (cpu: full size, a grid of "
                   "every --interactive-scale-th pixel, exact casts where it spreads over this many "
                   "display counts; 0: off)")
        ->check(settingCheck("interactive_refine_counts"));
    app.add_flag("--interactive-slice-knots", config.defaults.interactiveSliceKnots,
                 "Default slice knots for interactive pairs, without a target (cpu: each slice the slab "
                 "reads sampled once, the planes between reconstructed from it; mip, minip and mean)");
    app.add_flag(
        "--interactive-window-cull", config.defaults.interactiveWindowCull,
        "Default window culling for interactive pairs, without a target (cpu: mip and minip casts "
        "skip the planes the window cannot show; exact, but the cast is not cached for re-windowing)");
    app.add_option("--interactive-target-ms", interactiveTargetMs,
                   "Default frame-time target of interactive pairs (adaptive quality; 0: none, the fixed "
                   "--interactive-scale and --interactive-plane-step)")
        ->check(CLI::Range(0.0, proto::settingSpec("interactive_target_ms").max));
    app.add_option("--max-error-counts", maxErrorCounts,
                   "Default error budget of interactive pairs in 8-bit display counts (adaptive quality; "
                   "negative: none)")
        ->check(CLI::Range(-1.0, proto::settingSpec("max_error_counts").max));
    bool noIdleCalibration = false;
    app.add_flag("--no-idle-calibration", noIdleCalibration,
                 "Measure quality steps only on the pairs sessions were shown (default: an idle worker "
                 "also measures each kind of step no pair has measured yet, once, against a final pair)");
    app.add_option("--quality-ladder", qualityLadderFile,
                   "Interactive quality steps from a slabcast-bench quality.json measured on this machine "
                   "(default: the built-in measured ladder of the backend that serves)")
        ->check(CLI::ExistingFile);
    app.add_option("--filter", tuning.filter, "Volume filter:" + render::specHelp(render::FILTERS))
        ->check(CLI::IsMember(render::specNames(render::FILTERS)))
        ->capture_default_str();
    app.add_option("--texture-precision", tuning.precision,
                   "What the resident volume holds:" + render::specHelp(render::PRECISIONS))
        ->check(CLI::IsMember(render::specNames(render::PRECISIONS)))
        ->capture_default_str();
    app.add_option("--log-level", logLevel, "trace, debug, info, warn, error")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
    app.set_version_flag("--version", SERVER_VERSION);
    // A configuration file whose keys are the long option names (TOML or INI; deploy/slabcast.conf);
    // the command line wins over the file, and an unknown key is an error, not a silent typo.
    app.set_config("--config", "", "Read options from this TOML/INI file (keys: the long option names)")
        ->check(CLI::ExistingFile);
    app.allow_config_extras(CLI::config_extras_mode::error);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }

    auto logger = spdlog::stderr_color_mt("slabcast-server");
    spdlog::set_default_logger(logger);
    spdlog::set_level(spdlog::level::from_str(logLevel));

    auto usageError = [&](const std::string& message) {
        std::cerr << "slabcast-server: " << message << "\nUsage: " << app.get_name()
                  << " [OPTIONS]; see --help\n";
        return 2;
    };
    for (const auto& f : net::limitFields()) {
        if (auto r = proto::checkLimit(f.name, limits.at(f.name)); !r) {
            return usageError(r.error().message);
        }
        f.set(config, limits.at(f.name));
    }
    if (!token.empty() && !config.tokenFile.empty()) {
        return usageError("--token and --token-file go one at a time");
    }
    if (!token.empty()) {
        config.tokens = access::TokenTable::single(token);
    } else if (!config.tokenFile.empty()) {
        auto read = access::TokenTable::readFile(config.tokenFile);
        if (!read) {
            return usageError(read.error().message);
        }
        config.tokens = std::move(read.value());
    }
    std::unique_ptr<access::AuditLog> auditLog;
    if (!auditLogPath.empty()) {
        auto opened = access::AuditLog::open(auditLogPath);
        if (!opened) {
            return usageError(opened.error().message);
        }
        auditLog = std::move(opened.value());
    }
    if (config.tlsCertPath.empty() != config.tlsKeyPath.empty()) {
        return usageError("--tls-cert and --tls-key go together");
    }
    if (config.tokens.empty() && !isLoopback(config.bindAddress) && !allowNoToken) {
        return usageError("--bind " + config.bindAddress +
                          " is not loopback: give --token or --token-file (or --allow-no-token)");
    }
    config.defaults.finalEncoding = *proto::encodingFromName(finalEncoding);
    config.defaults.interactiveEncoding = *proto::encodingFromName(interactiveEncoding);
    config.defaults.interactive = !noInteractive;
    // A fixed knob (--interactive-scale, ...) without a target means the fixed setting: the rule of
    // the settings message (proto::clearsTargets), over the options given.
    if (proto::clearsTargets([&app](std::string_view key) {
            const auto& spec = proto::settingSpec(key);
            return (spec.fixedKnob || spec.target) && app.count(optionName(key)) > 0;
        })) {
        interactiveTargetMs = 0;
        maxErrorCounts = -1;
    }
    config.defaults.interactiveTargetMs =
        interactiveTargetMs > 0 ? std::optional<double>(interactiveTargetMs) : std::nullopt;
    config.defaults.maxErrorCounts =
        maxErrorCounts >= 0 ? std::optional<double>(maxErrorCounts) : std::nullopt;
    // The quality ladder is the chosen backend's (QualityLadder::builtIn(backend), or its rows of a
    // --quality-ladder file); auto's choice is known once the first worker is up
    // (RenderServiceOptions::chooseLadder), so a file is checked here against cpu's rows, which auto
    // chooses on a machine without a GPU.
    nlohmann::json ladderFile;
    if (!qualityLadderFile.empty()) {
        std::ifstream in(qualityLadderFile);
        ladderFile = nlohmann::json::parse(in, nullptr, false);
        if (ladderFile.is_discarded()) {
            return usageError("--quality-ladder " + qualityLadderFile + " is not JSON");
        }
        auto read = session::QualityLadder::fromBenchJson(ladderFile,
                                                          backend == render::AUTO_BACKEND ? "cpu" : backend);
        if (!read) {
            return usageError("--quality-ladder " + qualityLadderFile + ": " + read.error().message);
        }
    }
    config.rendererOptions = {{"filter", tuning.filter}, {"texture_precision", tuning.precision}};
    if (volumes.empty() && catalogDir.empty()) {
        volumes.push_back("phantom");
    }

    // SIGINT, SIGTERM and SIGHUP are taken by one thread with sigwait; every other thread blocks
    // them, so a signal never interrupts lws or the renderer.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    sigaddset(&signals, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    ::signal(SIGPIPE, SIG_IGN);

    auto catalog =
        session::Catalog::list(volumes, catalogDir, [](const std::string& w) { spdlog::warn("{}", w); });
    if (!catalog) {
        spdlog::error("{}", catalog.error().message);
        return 1;
    }
    if (catalog->entries().empty()) {
        spdlog::error("no volume to serve");
        return 1;
    }
    spdlog::info("{} volume(s) in the catalogue; loading {}{}", catalog->entries().size(),
                 preload ? "all now" : "each on its first open (--volume ones now)",
                 residentMb > 0 ? fmt::format(", at most {:g} MiB resident", residentMb) : "");

    auto placement = placeWorkers(devices, renderWorkers, backend == "gl" || backend == render::AUTO_BACKEND);
    if (!placement) {
        return usageError(placement.error().message);
    }
    session::ServerMetrics metrics;
    // The first worker makes the backend asked for (auto probes); the others, and remakes, use what it
    // chose. Written on the first worker's thread before start() goes on to the next worker.
    std::mutex chosenMutex;
    std::string chosenBackend;
    auto makeRenderer = [&](int worker) -> proto::Result<std::unique_ptr<render::Renderer>> {
        std::string use = backend;
        {
            std::lock_guard lock(chosenMutex);
            if (!chosenBackend.empty()) {
                use = chosenBackend;
            }
        }
        auto made = render::makeBackend(
            use, glApi, [worker](const std::string& line) { spdlog::info("renderer {}: {}", worker, line); },
            tuning, placement->eglDevices.at(static_cast<std::size_t>(worker)));
        if (!made) {
            return made.error();
        }
        std::lock_guard lock(chosenMutex);
        if (chosenBackend.empty()) {
            chosenBackend = made->backend;
        }
        return std::move(made->renderer);
    };
    session::RenderServiceOptions renderOptions;
    renderOptions.workers = static_cast<int>(placement->eglDevices.size());
    if (backend == "gl") {  // with auto the probe may choose cpu: the renderer's own name says which
        renderOptions.devices = placement->labels;
    }
    renderOptions.idleFinal = std::chrono::milliseconds(config.idleFinalMs);
    renderOptions.residentBudgetBytes = static_cast<uint64_t>(residentMb * 1024 * 1024);
    renderOptions.preload = preload;
    renderOptions.warn = [](const std::string& w) { spdlog::warn("{}", w); };
    renderOptions.chooseLadder = [&]() -> session::QualityLadder {
        std::string chosen;
        {
            std::lock_guard lock(chosenMutex);
            chosen = chosenBackend;
        }
        if (ladderFile.is_null()) {
            return session::QualityLadder::builtIn(chosen);
        }
        auto read = session::QualityLadder::fromBenchJson(ladderFile, chosen);
        if (read) {
            return std::move(*read);
        }
        spdlog::warn("--quality-ladder {}: {}; serving the built-in {} ladder", qualityLadderFile,
                     read.error().message, chosen);
        return session::QualityLadder::builtIn(chosen);
    };
    renderOptions.idleCalibration = !noIdleCalibration;
    if (const char* spec = std::getenv(session::FaultInjection::ENVIRONMENT_VARIABLE); spec && *spec) {
        auto faults = session::FaultInjection::parse(spec);
        if (!faults) {
            return usageError(faults.error().message);
        }
        spdlog::warn("fault injection on ({}): {}", session::FaultInjection::ENVIRONMENT_VARIABLE,
                     faults.value()->describe());
        renderOptions.faults = std::move(faults.value());
    }
    session::RenderService render(catalog.value(), metrics, makeRenderer, renderOptions);
    net::StreamServer* serverPointer = nullptr;
    std::atomic<net::StreamServer*> wakeTarget{nullptr};
    auto started = render.start([&wakeTarget] {
        if (auto* s = wakeTarget.load()) {
            s->wake();
        }
    });
    if (!started) {
        spdlog::error("{}", started.error().message);
        return 1;
    }
    spdlog::info("renderer {} (backend {}), {} render worker(s), {} up", started.value(), chosenBackend,
                 renderOptions.workers, render.workersUp());
    metrics.setRenderer(chosenBackend, started.value());
    {
        std::vector<std::pair<std::string, double>> steps;
        for (const auto& step : render.ladder().steps()) {
            steps.emplace_back(render::name(step.setting), step.meanErrorCounts);
        }
        metrics.setQualityLadder(std::move(steps));
    }
    config.qualityLadder = render.ladder().toJson();

    lws_set_log_level(LLL_ERR | LLL_WARN, [](int level, const char* line) {
        std::string text = line;
        while (!text.empty() && text.back() == '\n') {
            text.pop_back();
        }
        if (level == LLL_ERR) {
            spdlog::error("lws: {}", text);
        } else {
            spdlog::warn("lws: {}", text);
        }
    });
    net::StreamServer server(config, catalog.value(), render, metrics, started.value());
    server.setAuditLog(auditLog.get());
    serverPointer = &server;
    auto port = server.listen();
    if (!port) {
        spdlog::error("{}", port.error().message);
        render.stop();
        return 1;
    }
    wakeTarget = serverPointer;

    std::atomic<bool> done{false};
    std::thread signalThread([&] {
        const timespec poll{0, 200'000'000};
        while (!done.load()) {
            const int s = sigtimedwait(&signals, nullptr, &poll);
            if (s == SIGHUP) {
                server.requestReload();  // tokens and audit log, on the service thread
                continue;
            }
            if (s == SIGINT || s == SIGTERM) {
                spdlog::info("signal {}: stopping", s);
                server.markNotReady("stopping (signal " + std::to_string(s) + ")");
                server.requestStop("signal " + std::to_string(s));
                return;
            }
        }
    });

    // The render service has started and uploaded every catalogue volume (RenderService::start), so
    // the server is ready: /readyz answers 200 from here on.
    server.markReady();
    const std::string host = config.bindAddress.empty() ? "0.0.0.0" : config.bindAddress;
    const char* scheme = config.tlsCertPath.empty() ? "http" : "https";
    std::printf("slabcast-server ready port=%d url=%s://%s:%d/ stream=%s://%s:%d/stream backend=\"%s\"\n",
                port.value(), scheme, host.c_str(), port.value(), config.tlsCertPath.empty() ? "ws" : "wss",
                host.c_str(), port.value(), started.value().c_str());
    std::fflush(stdout);

    server.run();
    done = true;
    signalThread.join();
    wakeTarget = nullptr;
    render.stop();
    spdlog::info("stopped");
    return 0;
}

}  // namespace slabcast::server
