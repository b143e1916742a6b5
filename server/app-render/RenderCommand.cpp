#include "app-render/RenderCommand.hpp"

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app-render/Benchmark.hpp"
#include "app-render/ImageFiles.hpp"
#include "render/Backends.hpp"
#include "render/RendererFactory.hpp"
#include "slabcast/payload/ImageFileWriter.hpp"
#include "slabcast/proto/Geometry.hpp"
#include "slabcast/proto/ViewCodec.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::app {

namespace {

constexpr int EXIT_RENDER_FAILED = 1;
constexpr int EXIT_BAD_INPUT = 2;

struct Options {
    std::string volume = "phantom";
    std::string view = "{}";
    std::string left, right, anaglyph, sideBySide;
    std::string backend{render::AUTO_BACKEND};
    render::RendererTuning tuning;
    std::string glApi = "auto";
    bool bench = false;
    bool benchWindow = false;
    bool benchTables = false;
    std::string benchViews;
    std::string benchEncoding;
    int benchPairs = 200;
    double benchSeconds = 5;
    bool quiet = false;
};

int fail(int code, const std::string& message) {
    std::cerr << "slabcast-render: " << message << "\n";
    if (code == EXIT_BAD_INPUT) {
        std::cerr << "usage: slabcast-render --volume PATH|phantom --view JSON --left L.png --right R.png "
                     "[--backend "
                  << render::specList(render::BACKENDS, "|", "|") << "] [--gl "
                  << render::specList(render::GL_APIS, "|", "|") << "] (see --help)\n";
    }
    return code;
}

// --view takes JSON text, or @FILE for a file holding it.
proto::Result<std::string> viewText(const std::string& arg) {
    if (arg.empty() || arg[0] != '@') {
        return arg;
    }
    std::ifstream in(arg.substr(1));
    if (!in) {
        return proto::makeError(proto::ErrorCode::NotFound, "--view " + arg + ": cannot read the file");
    }
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

// Progress for long loads: a line every 10% on a pipe, an updating line on a terminal.
proto::Result<std::shared_ptr<const volume::Volume>> loadWithProgress(const std::string& source, bool quiet) {
    volume::LoadOptions options;
    const bool tty = isatty(STDERR_FILENO) != 0;
    int lastDecile = -1;
    options.progress = [&](double fraction, const std::string& what) {
        if (quiet) {
            return;
        }
        const int decile = static_cast<int>(fraction * 10);
        if (tty) {
            std::fprintf(stderr, "\rloading %3.0f%% %s\033[K", fraction * 100, what.c_str());
            if (fraction >= 1) {
                std::fprintf(stderr, "\n");
            }
        } else if (decile != lastDecile) {
            std::fprintf(stderr, "loading %3.0f%% %s\n", fraction * 100, what.c_str());
        }
        lastDecile = decile;
    };
    options.warn = [](const std::string& message) { std::fprintf(stderr, "warning: %s\n", message.c_str()); };
    return volume::loadVolume(source, options);
}

}  // namespace

int runRenderCommand(int argc, char** argv) {
    Options o;
    CLI::App app{
        "slabcast-render: renders a stereo pair of thick-slab projections (MIP, MinIP, mean) of a CT "
        "volume.\n"
        "The view is the protocol's JSON view object (proto/messages.json); a partial object changes only\n"
        "what it names, e.g. --view '{\"slab\": {\"thickness_mm\": 37.5}, \"mode\": \"mean\"}'."};
    app.add_option("--volume", o.volume,
                   "DICOM series folder, .nii/.nii.gz, .nrrd/.nhdr, or phantom[:NXxNYxNZ[:SEED]]")
        ->capture_default_str();
    app.add_option("--view", o.view, "view JSON, or @FILE");
    app.add_option("--left", o.left, "left eye image file (.png, 8 or 16 bits per the view)");
    app.add_option("--right", o.right, "right eye image file");
    app.add_option("--anaglyph", o.anaglyph, "red-cyan anaglyph image file (red = left eye)");
    app.add_option("--side-by-side", o.sideBySide, "side-by-side image file (left | right)");
    app.add_option("--backend", o.backend, "renderer:" + render::specHelp(render::BACKENDS))
        ->check(CLI::IsMember(render::backendNames()))
        ->capture_default_str();
    app.add_option("--filter", o.tuning.filter, "volume filter:" + render::specHelp(render::FILTERS))
        ->check(CLI::IsMember(render::specNames(render::FILTERS)))
        ->capture_default_str();
    app.add_option("--texture-precision", o.tuning.precision,
                   "what the resident volume holds:" + render::specHelp(render::PRECISIONS))
        ->check(CLI::IsMember(render::specNames(render::PRECISIONS)))
        ->capture_default_str();
    app.add_option("--gl", o.glApi, "GL context API:" + render::specHelp(render::GL_APIS))
        ->check(CLI::IsMember(render::glApiNames()))
        ->capture_default_str();
    app.add_flag("--bench", o.bench, "render the view repeatedly with every cache off; last line JSON");
    app.add_flag("--bench-window", o.benchWindow,
                 "benchmark window/level-only changes via the cached projection");
    app.add_flag("--bench-tables", o.benchTables,
                 "the paper's Tables 1 and 2 (N = 1..45, mip/mean, rotation)");
    app.add_option("--bench-views", o.benchViews,
                   "benchmark a sequence of views: FILE of JSON lines, each a view patch on --view "
                   "(e.g. slabcast-load --print-views); last line JSON")
        ->check(CLI::ExistingFile);
    app.add_option("--bench-encoding", o.benchEncoding,
                   "--bench-views: also encode each pair's eyes in this encoding, on the render thread "
                   "after its render (the CPU time a pair then includes what a server's encoder spends)")
        ->check(CLI::IsMember(proto::encodingNames()));
    app.add_option("--bench-pairs", o.benchPairs, "most pairs per benchmark")->check(CLI::Range(1, 100000));
    app.add_option("--bench-seconds", o.benchSeconds, "most seconds per benchmark")
        ->check(CLI::Range(0.01, 3600.0));
    app.add_flag("--quiet", o.quiet, "no progress output");
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        return fail(EXIT_BAD_INPUT, e.what());
    }

    // Everything that can be checked is checked before the volume is loaded or anything is written.
    auto text = viewText(o.view);
    if (!text) {
        return fail(EXIT_BAD_INPUT, text.error().message);
    }
    proto::View view = proto::View::defaults();
    std::vector<std::string> ignored;
    if (auto r = proto::applyViewPatchText(view, *text, &ignored); !r) {
        return fail(EXIT_BAD_INPUT, r.error().message);
    }
    for (const auto& field : ignored) {
        std::fprintf(stderr, "warning: unknown view field %s ignored\n", field.c_str());
    }
    std::vector<proto::View> benchViews;
    if (!o.benchViews.empty()) {
        std::ifstream in(o.benchViews);
        std::string line;
        for (int number = 1; std::getline(in, line); ++number) {
            if (line.find_first_not_of(" \t\r") == std::string::npos) {
                continue;
            }
            proto::View v = view;
            if (auto r = proto::applyViewPatchText(v, line); !r) {
                return fail(EXIT_BAD_INPUT, "--bench-views " + o.benchViews + " line " +
                                                std::to_string(number) + ": " + r.error().message);
            }
            benchViews.push_back(v);
        }
        if (benchViews.empty()) {
            return fail(EXIT_BAD_INPUT, "--bench-views " + o.benchViews + ": no views in it");
        }
    }
    const bool benchmarking = o.bench || o.benchWindow || o.benchTables || !benchViews.empty();
    const std::vector<std::string> outputs = {o.left, o.right, o.anaglyph, o.sideBySide};
    bool anyOutput = false;
    for (const auto& path : outputs) {
        if (path.empty()) {
            continue;
        }
        anyOutput = true;
        if (auto r = payload::checkImageWritable(path); !r) {
            return fail(EXIT_BAD_INPUT, r.error().message);
        }
    }
    if (!anyOutput && !benchmarking) {
        return fail(EXIT_BAD_INPUT,
                    "nothing to do: give --left/--right, --anaglyph, --side-by-side or --bench");
    }

    auto volume = loadWithProgress(o.volume, o.quiet);
    if (!volume) {
        return fail(EXIT_BAD_INPUT, "--volume " + o.volume + ": " + volume.error().message);
    }
    if (auto g = proto::stereoGeometry(view, (*volume)->shape()); !g) {
        return fail(EXIT_BAD_INPUT, g.error().message);
    }
    for (std::size_t i = 0; i < benchViews.size(); ++i) {
        if (auto g = proto::stereoGeometry(benchViews[i], (*volume)->shape()); !g) {
            return fail(EXIT_BAD_INPUT,
                        "--bench-views view " + std::to_string(i + 1) + ": " + g.error().message);
        }
    }

    // auto: the probe's choice and every candidate's timing go to stderr (BackendProbe.hpp).
    auto made = render::makeBackend(
        o.backend, o.glApi,
        [&](const std::string& line) {
            if (!o.quiet) {
                std::fprintf(stderr, "renderer: %s\n", line.c_str());
            }
        },
        o.tuning);
    if (!made) {
        return fail(EXIT_RENDER_FAILED, made.error().message);
    }
    render::Renderer& renderer = *made->renderer;
    auto id = renderer.addVolume(*volume);
    if (!id) {
        return fail(EXIT_RENDER_FAILED, id.error().message);
    }
    if (!o.quiet) {
        const auto& v = **volume;
        std::fprintf(stderr, "volume %s: %dx%dx%d voxels of %.3gx%.3gx%.3g mm; renderer %s\n", v.name.c_str(),
                     v.dims.x, v.dims.y, v.dims.z, v.spacingMm.x, v.spacingMm.y, v.spacingMm.z,
                     renderer.name().c_str());
    }

    if (anyOutput) {
        render::RenderStats stats;
        auto pair = renderer.render(*id, view, {}, &stats);
        if (!pair) {
            return fail(EXIT_RENDER_FAILED, pair.error().message);
        }
        struct Job {
            const std::string& path;
            Composition composition;
            bool left;
        };
        for (const Job& job : {Job{o.left, Composition::Grey, true}, Job{o.right, Composition::Grey, false},
                               Job{o.anaglyph, Composition::Anaglyph, true},
                               Job{o.sideBySide, Composition::SideBySide, true}}) {
            if (job.path.empty()) {
                continue;
            }
            if (auto r = writeImage(job.path, *pair, job.composition, job.left); !r) {
                return fail(EXIT_RENDER_FAILED, r.error().message);
            }
            if (!o.quiet) {
                std::fprintf(stderr, "wrote %s\n", job.path.c_str());
            }
        }
    }

    const BenchLimits limits{o.benchPairs, o.benchSeconds, 2};
    if (o.benchTables) {
        auto tables = paperTables(renderer, *id, (*volume)->spacingMm.z, view, limits);
        if (!tables) {
            return fail(EXIT_RENDER_FAILED, tables.error().message);
        }
        std::printf("%s\n", tables->dump().c_str());
    }
    if (!benchViews.empty()) {
        auto r = benchmarkViews(renderer, *id, benchViews, limits, proto::encodingFromName(o.benchEncoding));
        if (!r) {
            return fail(EXIT_RENDER_FAILED, r.error().message);
        }
        nlohmann::json j = {
            {"pairs", r->pairs},
            {"views", benchViews.size()},
            {"distinct_views_rendered", r->distinctViews},
            {"pairs_per_s", r->pairsPerS()},
            {"ms_per_pair_mean", r->pairs ? r->totalMs / r->pairs : 0.0},
            {"ms_per_pair_median", r->medianMs},
            {"cpu_ms_per_pair", r->pairs ? r->cpuMs / r->pairs : 0.0},
            {"encoding", o.benchEncoding.empty() ? nlohmann::json() : nlohmann::json(o.benchEncoding)},
            {"encode_ms_per_pair_mean", r->pairs ? r->encodeMs / r->pairs : 0.0},
            {"bytes_per_pair_mean", r->pairs ? r->bytes / r->pairs : 0.0},
            {"renderer", renderer.name()},
            {"backend", made->backend},
            {"bench_views", o.benchViews}};
        std::printf("%s\n", j.dump().c_str());
    }
    for (bool windowOnly : {false, true}) {
        if (windowOnly ? !o.benchWindow : !o.bench) {
            continue;
        }
        auto r = benchmarkView(renderer, *id, view, windowOnly, limits);
        if (!r) {
            return fail(EXIT_RENDER_FAILED, r.error().message);
        }
        nlohmann::json j = benchToJson(*r);
        j["renderer"] = renderer.name();
        j["backend"] = made->backend;
        j["window_only"] = windowOnly;
        j["planes"] = proto::slabPlanes(view, (*volume)->shape()).count;
        j["volume"] = {
            {"dims", {(*volume)->dims.x, (*volume)->dims.y, (*volume)->dims.z}},
            {"spacing_mm", {(*volume)->spacingMm.x, (*volume)->spacingMm.y, (*volume)->spacingMm.z}}};
        j["view"] = proto::viewToJson(view);
        std::printf("%s\n", j.dump().c_str());
    }
    return 0;
}

}  // namespace slabcast::app
