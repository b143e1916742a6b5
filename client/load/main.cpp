// slabcast-load: N concurrent websocket clients replaying a reading-room interaction against a
// slabcast-server; prints a table, writes JSON and CSV. Exit 0 for a clean run, 1 when any pair was
// lost, wrong or any error came, 2 for a bad command line.

#include <arpa/inet.h>
#include <sys/resource.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>

#include "LoadRunner.hpp"
#include "MetricsScrape.hpp"
#include "SoakRunner.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/SettingsSchema.hpp"

namespace {

bool isLoopbackHost(const std::string& host) {
    if (host == "localhost" || host == "::1") {
        return true;
    }
    in_addr a{};
    return inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

double processCpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

}  // namespace

int main(int argc, char** argv) {
    using slabcast::load::LoadOptions;
    CLI::App app{"slabcast-load: measures how many stereo pairs a slabcast-server streams"};
    LoadOptions o;
    bool allowRemote = false;
    bool printViews = false;
    std::string jsonPath, csvPath, encoding, interactiveEncoding, slowLinkEncoding;
    int jpegQuality = 0;
    bool noInteractive = false;
    app.add_option("--host", o.host, "Server address (loopback unless --allow-remote)");
    auto* portOption = app.add_option("--port", o.port, "Server port (required but with --print-views)")
                           ->check(CLI::Range(1, 65535));
    app.add_option("--token", o.token, "Token, when the server requires one");
    app.add_flag("--allow-remote", allowRemote, "Allow a non-loopback server address");
    app.add_option("--clients", o.clients, "Concurrent clients")->check(CLI::Range(1, 1024));
    app.add_option("--rate", o.commandsPerS, "View commands a second, per client")
        ->check(CLI::Range(0.1, 10000.0));
    app.add_option("--duration", o.durationS, "Seconds of commands")->check(CLI::Range(0.1, 86400.0));
    app.add_option("--count", o.maxCommands, "At most this many commands per client (0: no limit)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--drain", o.drainS, "Seconds to wait for the last command's final pair")
        ->check(CLI::Range(0.0, 600.0));
    app.add_option("--volume", o.volumes,
                   "Catalogue id, sent as /stream?volume=ID too (repeatable: client k opens the k-th modulo "
                   "the list; default: the catalogue's first)");
    app.add_option(
           "--reconnect", o.reconnects,
           "Reopen a lost connection up to this many attempts a loss (back-off 250 ms doubling to 8 s, "
           "as slabcast-view), at the state of the last command sent; 0: a loss ends the client")
        ->check(CLI::Range(0, 100));
    app.add_option("--script", o.script.name,
                   "Interaction: reading-room, wl-drag, slab-scroll, rotate, static")
        ->check(CLI::IsMember(slabcast::load::scriptNames()));
    app.add_option("--width", o.script.width, "Image width")->check(CLI::Range(1, 8192));
    app.add_option("--height", o.script.height, "Image height")->check(CLI::Range(1, 8192));
    app.add_option("--bits", o.script.bits, "Bits a pixel")->check(CLI::IsMember({8, 16}));
    app.add_option("--samples-per-slice", o.script.samplesPerSlice, "Planes per slice spacing");
    app.add_option("--thickness", o.script.thicknessMm,
                   "Slab thickness in mm (the thickness phase varies it)");
    app.add_option("--first-index", o.firstIndex,
                   "Script index client 0 starts at (another run's states are not served from cache)")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--stagger", o.stagger, "Script offset between clients (0: all look at the same state)");
    app.add_option("--encoding", encoding, "Final pairs' encoding")
        ->check(CLI::IsMember(slabcast::proto::settingSpec("encoding").names));
    app.add_option("--interactive-encoding", interactiveEncoding, "Interactive pairs' encoding")
        ->check(CLI::IsMember(slabcast::proto::settingSpec("interactive_encoding").names));
    app.add_option(
           "--slow-link-encoding", slowLinkEncoding,
           "Offer this encoding for finals on a link under 10 Mbit/s (as slabcast-view offers jpeg_ls)")
        ->check(CLI::IsMember(slabcast::proto::settingSpec("slow_link_encoding").names));
    app.add_option("--jpeg-quality", jpegQuality, "JPEG quality")->check(CLI::Range(1, 100));
    bool video = false;
    app.add_flag("--video", video,
                 "Offer the h264 stream for interactive pairs (--interactive-encoding h264); each frame must "
                 "decode, and only the finals are compared across clients");
    app.add_option("--interactive-scale", o.interactiveScale, "Interactive downscale (default: the server's)")
        ->check(CLI::IsMember({1, 2, 4}));
    app.add_flag("--no-interactive", noInteractive, "Ask for final-quality pairs only");
    double interactiveTargetMs = 0, maxErrorCounts = -1;
    int interactivePlaneStep = 0;
    int interactiveRefineCounts = 0;
    bool interactiveSliceKnots = false;
    bool interactiveWindowCull = false;
    app.add_option("--interactive-target-ms", interactiveTargetMs,
                   "Adaptive interactive quality: a frame-time target (settings interactive_target_ms)")
        ->check(CLI::Range(1.0, 10000.0));
    app.add_option(
           "--max-error-counts", maxErrorCounts,
           "Adaptive interactive quality: an error budget in display counts (settings max_error_counts)")
        ->check(CLI::Range(0.0, 255.0));
    bool noTarget = false;
    app.add_flag("--no-interactive-target", noTarget,
                 "Clear the server's default frame-time target (interactive_target_ms null): with "
                 "--max-error-counts alone, the cheapest step within the budget");
    app.add_option("--interactive-plane-step", interactivePlaneStep,
                   "Interactive pairs cast every k-th plane")
        ->check(CLI::Range(1, 8));
    app.add_option("--interactive-refine-counts", interactiveRefineCounts,
                   "Interactive pairs refined at this many display counts (cpu; with --interactive-scale)")
        ->check(CLI::Range(1, 255));
    app.add_flag("--interactive-slice-knots", interactiveSliceKnots,
                 "Interactive pairs sample each slice once (cpu; settings interactive_slice_knots)");
    app.add_flag("--interactive-window-cull", interactiveWindowCull,
                 "Interactive casts skip what the window hides (cpu mip and minip; settings "
                 "interactive_window_cull)");
    app.add_flag("--print-views", printViews,
                 "Print the view patches the run would send, as JSON lines, and exit (no server needed; "
                 "for slabcast-render --bench-views)");
    slabcast::load::SoakOptions soak;
    std::string soakCsv = "soak.csv", soakPlot;
    auto* soakOption =
        app.add_option("--soak", soak.durationS,
                       "Soak for this many seconds: well-behaved rounds plus misbehaving clients at "
                       "once, sampling the server's RSS (client/load/README.md)")
            ->check(CLI::Range(5.0, 86400.0));
    app.add_option("--server-pid", soak.serverPid,
                   "Soak: read RSS from /proc/PID (default: the server's /metrics)")
        ->check(CLI::PositiveNumber);
    app.add_option("--soak-warmup", soak.warmupS,
                   "Soak: seconds before the RSS fit (default: a quarter, >= 10)");
    app.add_option("--soak-max-slope", soak.maxSlopeMbPerHour, "Soak: RSS slope bound after warm-up, MB/h")
        ->check(CLI::PositiveNumber);
    app.add_option("--soak-csv", soakCsv, "Soak: RSS samples as CSV (default soak.csv)");
    app.add_option("--soak-plot", soakPlot, "Soak: a PNG plot of RSS and the fit (gnuplot)");
    app.add_option("--save-pairs", o.savePairsDir,
                   "Save pairs as they arrive into this folder (created), with the view each shows: every "
                   "5th of each quality setting, for slabcast-bench verify-pairs");
    app.add_option("--save-pairs-per-setting", o.savePairsPerSetting, "At most this many saved per setting")
        ->check(CLI::Range(1, 10000));
    app.add_option("--json", jsonPath, "Write the report as JSON here");
    app.add_option("--csv", csvPath, "Write per-client rows and the total as CSV here");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    if (!o.savePairsDir.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(o.savePairsDir, ec);
        if (ec) {
            std::cerr << "slabcast-load: cannot create " << o.savePairsDir << ": " << ec.message() << "\n";
            return 2;
        }
    }
    if (printViews) {
        for (const auto& v : slabcast::load::scriptedViews(o)) {
            std::cout << v.dump() << "\n";
        }
        return 0;
    }
    if (portOption->count() == 0) {
        std::cerr << "slabcast-load: --port is required (see --help)\n";
        return 2;
    }
    if (!allowRemote && !isLoopbackHost(o.host)) {
        std::cerr << "slabcast-load: " << o.host
                  << " is not a loopback address; pass --allow-remote to load it\n";
        return 2;
    }
    if (!encoding.empty()) {
        o.settings["encoding"] = encoding;
    }
    if (video) {
        interactiveEncoding = "h264";
    }
    if (!interactiveEncoding.empty()) {
        o.settings["interactive_encoding"] = interactiveEncoding;
    }
    if (!slowLinkEncoding.empty()) {
        o.settings["slow_link_encoding"] = slowLinkEncoding;
    }
    if (jpegQuality > 0) {
        o.settings["jpeg_quality"] = jpegQuality;
    }
    if (o.interactiveScale > 0) {
        o.settings["interactive_scale"] = o.interactiveScale;
    }
    if (noInteractive) {
        o.settings["interactive"] = false;
    }
    if (interactiveTargetMs > 0) {
        o.settings["interactive_target_ms"] = interactiveTargetMs;
    } else if (noTarget) {
        o.settings["interactive_target_ms"] = nullptr;
    }
    if (maxErrorCounts >= 0) {
        o.settings["max_error_counts"] = maxErrorCounts;
    }
    if (interactivePlaneStep > 0) {
        o.settings["interactive_plane_step"] = interactivePlaneStep;
    }
    if (interactiveRefineCounts > 0) {
        o.settings["interactive_refine_counts"] = interactiveRefineCounts;
    }
    if (interactiveSliceKnots) {
        o.settings["interactive_slice_knots"] = true;
    }
    if (interactiveWindowCull) {
        o.settings["interactive_window_cull"] = true;
    }
    if (soakOption->count() > 0) {
        soak.load = o;
        auto report = slabcast::load::runSoak(soak);
        if (!report) {
            std::cerr << "slabcast-load: " << report.error().message << "\n";
            return 1;
        }
        std::cout << report->table();
        if (!report->write(soakCsv, soakPlot)) {
            std::cerr << "slabcast-load: could not write " << soakCsv
                      << (soakPlot.empty() ? "" : " or " + soakPlot) << "\n";
            return 1;
        }
        return report->clean() ? 0 : 1;
    }
    const auto before = slabcast::load::scrapeMetrics(o.host, o.port);
    const double cpuBefore = processCpuSeconds();
    auto report = slabcast::load::runLoad(o);
    if (!report) {
        std::cerr << "slabcast-load: " << report.error().message << "\n";
        return 1;
    }
    report->resources.loadCpuS = processCpuSeconds() - cpuBefore;
    const auto after = slabcast::load::scrapeMetrics(o.host, o.port);
    if (before && after) {
        namespace metric = slabcast::proto::metric;
        auto delta = [&](const slabcast::proto::MetricSpec& m) {
            return slabcast::load::metricDelta(before.value(), after.value(), m);
        };
        auto& r = report->resources;
        r.serverKnown = true;
        r.serverCpuS = delta(metric::PROCESS_CPU_SECONDS);
        r.serverPairs = delta(metric::PAIRS_SENT);
        r.serverRenders = delta(metric::RENDERS);
        r.serverProjectionCacheHits = delta(metric::PROJECTION_CACHE_HITS);
        r.serverCoalesced = delta(metric::PAIRS_COALESCED);
    } else {
        report->resources.serverUnavailable = !before ? before.error().message : after.error().message;
    }
    report->settings = {{"host", o.host},
                        {"port", o.port},
                        {"clients", o.clients},
                        {"commands_per_s", o.commandsPerS},
                        {"duration_s", o.durationS},
                        {"max_commands", o.maxCommands},
                        {"script", o.script.name},
                        {"width", o.script.width},
                        {"height", o.script.height},
                        {"bits", o.script.bits},
                        {"samples_per_slice", o.script.samplesPerSlice},
                        {"stagger", o.stagger},
                        {"volumes", o.volumes},
                        {"reconnect", o.reconnects},
                        {"stream_settings", o.settings}};
    std::cout << report->table();
    if (!jsonPath.empty()) {
        std::ofstream(jsonPath) << report->toJson().dump(2) << "\n";
    }
    if (!csvPath.empty()) {
        std::ofstream(csvPath) << report->csv();
    }
    return report->clean() ? 0 : 1;
}
