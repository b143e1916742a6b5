// slabcast-bench: the speed/accuracy benches in one program.
//   slabcast-bench quality [--volume V] [--backend B]... [--settings S,..] [--view JSON] --out DIR
//                          [--quick]
//   slabcast-bench paper   [--volume V] [--backend B]... --out DIR [--quick]
//   slabcast-bench scale   [--volume V] [--backend B]... --out DIR [--quick]
//   slabcast-bench skip    [--volume V]... [--size S] [--seconds T] [--out DIR]
//   slabcast-bench verify-pairs --volume V --pairs DIR [--out FILE]
//   slabcast-bench encode  [--volume V] [--backend B] [--view JSON] [--rotated JSON] [--levels L,..]
//                          [--repeat N]
//   slabcast-bench video   [--volume V] [--backend B] [--view JSON] [--frames N] [--presets P,..]
//                          [--kbps K,..] [--codecs h264,vp9] [--vp9-cpu-used S,..] [--vp9-aq-mode M]
//   slabcast-bench render  [slabcast-render's options]: slabcast-render --bench (the one render bench)
// quality, paper and scale print a table and write JSON, CSV and a gnuplot PNG into DIR.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "BenchCommands.hpp"
#include "app-render/RenderCommand.hpp"
#include "render/Backends.hpp"

int main(int argc, char** argv) {
    using namespace slabcast;
    CLI::App app{
        "slabcast-bench: what each quality knob costs and gains, the paper's tables, and how cost scales"};
    app.require_subcommand(1);
    bench::CommonOptions options;
    std::string out;
    auto common = [&](CLI::App* sub, const char* defaultOut) {
        sub->add_option("--volume", options.volume,
                        "Volume source: a DICOM folder or file, NIfTI, NRRD or phantom[:NXxNYxNZ]")
            ->capture_default_str();
        sub->add_option(
            "--backend", options.backends,
            "Renderer to measure (repeatable): a backend (cpu, gl) optionally followed by /FILTER and "
            "/PRECISION, e.g. gl/nearest, gl/half (default: every backend and knob variant)");
        sub->add_option("--gl", options.glApi, "GL API:" + render::specHelp(render::GL_APIS))
            ->check(CLI::IsMember(render::glApiNames()));
        sub->add_option("--out", out, "Output folder")->default_str(defaultOut);
        sub->add_option("--size", options.size, "Image width and height per eye")
            ->check(CLI::Range(16, 4096))
            ->capture_default_str();
        sub->add_option("--seconds", options.secondsPerCell, "Timing limit per measured cell (s)")
            ->check(CLI::Range(0.0, 60.0))
            ->capture_default_str();
        sub->add_flag("--quick", options.quick, "Small sizes, a few seconds, the same code path (for CI)");
    };
    CLI::App* quality =
        app.add_subcommand("quality", "Error against the float64 reference and pairs/s of every knob");
    common(quality, "bench-out/quality");
    quality
        ->add_option("--mode", options.mode,
                     "Projection measured: mip, minip or mean (the paper's averaging)")
        ->check(CLI::IsMember({"mip", "minip", "mean"}))
        ->capture_default_str();
    quality
        ->add_option("--settings", options.settings,
                     "Measure only these settings (comma-separated names as the table prints them, "
                     "e.g. s4r8,s1p1k,s1p1-jpeg85,s1p1-h264-1000), beside the accurate one (default: all)")
        ->delimiter(',');
    quality
        ->add_option(
            "--view", options.view,
            "Partial view JSON patched onto every measured view; a window in it replaces the "
            "lung, mediastinum and bone windows, e.g. '{\"window\": {\"level\": 100, \"width\": 200}}'")
        ->capture_default_str();
    CLI::App* paper =
        app.add_subcommand("paper", "The paper's Tables 1 and 2 and its pre-render figure, per backend");
    common(paper, "bench-out/paper");
    CLI::App* scale =
        app.add_subcommand("scale", "Cost against N, image size and volume size; fitted exponents");
    common(scale, "bench-out/scale");
    scale
        ->add_option("--sweeps", options.sweeps,
                     "Run only these (comma-separated): planes, image, volume, reading-room (default: all)")
        ->delimiter(',')
        ->check(CLI::IsMember({"planes", "image", "volume", "reading-room"}));
    bench::SkipOptions skipOptions;
    CLI::App* skip = app.add_subcommand(
        "skip", "The cpu brick skip's share of passes skipped and pairs/s, off and on alternating");
    skip->add_option("--volume", skipOptions.volumes, "Volume sources (repeatable), as for quality")
        ->capture_default_str();
    skip->add_option("--size", skipOptions.size, "Image width and height per eye")
        ->check(CLI::Range(16, 4096))
        ->capture_default_str();
    skip->add_option("--seconds", skipOptions.secondsPerCell, "Timing limit per cell (s)")
        ->check(CLI::Range(0.0, 60.0))
        ->capture_default_str();
    skip->add_option("--out", skipOptions.out, "Output folder")->capture_default_str();
    bench::VerifyPairsOptions verify;
    CLI::App* verifyPairs = app.add_subcommand(
        "verify-pairs",
        "The error of pairs slabcast-load --save-pairs saved, against the float64 reference, "
        "beside the error the server reported");
    verifyPairs->add_option("--volume", verify.volume, "The volume the server streamed")
        ->capture_default_str();
    verifyPairs->add_option("--pairs", verify.pairs, "The --save-pairs folder")->required();
    verifyPairs->add_option("--out", verify.out, "Write the table as JSON here");
    bench::EncodeOptions encodeOptions;
    CLI::App* encode = app.add_subcommand("encode", "Size and encode/decode time of each pair encoding");
    encode->add_option("--volume", encodeOptions.volume, "Volume source")->capture_default_str();
    encode->add_option("--backend", encodeOptions.backend, "Renderer:" + render::specHelp(render::BACKENDS))
        ->check(CLI::IsMember(render::backendNames()))
        ->capture_default_str();
    encode->add_option("--view", encodeOptions.view, "Partial view JSON")->capture_default_str();
    encode
        ->add_option("--rotated", encodeOptions.rotated,
                     "View patch applied after --view for the rotated cases")
        ->capture_default_str();
    encode
        ->add_option("--levels", encodeOptions.zstdLevels,
                     "zstd levels measured, with and without the row delta (comma-separated)")
        ->delimiter(',')
        ->check(CLI::Range(1, 22))
        ->capture_default_str();
    encode->add_option("--repeat", encodeOptions.repeat, "Encodings timed per case (the median is shown)")
        ->check(CLI::Range(1, 10000))
        ->capture_default_str();
    bench::VideoBenchOptions videoOptions;
    CLI::App* video = app.add_subcommand(
        "video", "The h264 stream's settings on a rotation drag: bytes, ms and error a pair");
    video->add_option("--volume", videoOptions.volume, "Volume source")->capture_default_str();
    video->add_option("--backend", videoOptions.backend, "Renderer:" + render::specHelp(render::BACKENDS))
        ->check(CLI::IsMember(render::backendNames()))
        ->capture_default_str();
    video->add_option("--view", videoOptions.view, "Partial view JSON")->capture_default_str();
    video->add_option("--frames", videoOptions.frames, "Frames of the drag")->check(CLI::Range(2, 10000));
    video->add_option("--presets", videoOptions.presets, "x264 presets")
        ->delimiter(',')
        ->capture_default_str();
    video->add_option("--kbps", videoOptions.bitratesKbps, "Bitrates in kbit/s")
        ->delimiter(',')
        ->check(CLI::Range(50, 100000))
        ->capture_default_str();
    video->add_option("--reference-every", videoOptions.referenceEvery, "Frames between float64 references")
        ->capture_default_str();
    video
        ->add_option("--codecs", videoOptions.codecs,
                     "Codecs: h264 (x264 at each preset, the protocol's stream), vp9 (libvpx realtime, "
                     "bench only)")
        ->delimiter(',')
        ->check(CLI::IsMember({"h264", "vp9"}))
        ->capture_default_str();
    video->add_option("--vp9-cpu-used", videoOptions.vp9CpuUsed, "vp9: libvpx realtime speeds (cpu-used)")
        ->delimiter(',')
        ->check(CLI::Range(5, 9))
        ->capture_default_str();
    video
        ->add_option("--vp9-aq-mode", videoOptions.vp9AqMode,
                     "vp9: aq-mode (0 off, 1 variance, 2 complexity, 3 cyclic)")
        ->check(CLI::Range(0, 3))
        ->capture_default_str();
    CLI::App* renderBench = app.add_subcommand(
        "render", "slabcast-render --bench with the options given (slabcast-render --help lists them)");
    renderBench->allow_extras();
    renderBench->prefix_command();
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? 0 : 2;
    }
    if (encode->parsed()) {
        return bench::runEncode(encodeOptions);
    }
    if (video->parsed()) {
        return bench::runVideo(videoOptions);
    }
    if (renderBench->parsed()) {
        // slabcast-render's own parser and bench: one render bench, two ways to call it.
        std::vector<std::string> args{"slabcast-bench render"};
        for (const auto& a : renderBench->remaining()) {
            args.push_back(a);
        }
        // Which bench: --bench unless one of the others is asked for (--bench-seconds is an option).
        const bool benchAsked = std::any_of(args.begin(), args.end(), [](const std::string& a) {
            return a == "--bench" || a == "--bench-window" || a == "--bench-tables" ||
                   a.rfind("--bench-views", 0) == 0;
        });
        if (!benchAsked) {
            args.emplace_back("--bench");
        }
        std::vector<char*> argvRender;
        for (auto& a : args) {
            argvRender.push_back(a.data());
        }
        return app::runRenderCommand(static_cast<int>(argvRender.size()), argvRender.data());
    }
    if (quality->parsed()) {
        options.out = out.empty() ? "bench-out/quality" : out;
        return bench::runQuality(options);
    }
    if (skip->parsed()) {
        return bench::runSkip(skipOptions);
    }
    if (verifyPairs->parsed()) {
        return bench::runVerifyPairs(verify);
    }
    if (paper->parsed()) {
        options.out = out.empty() ? "bench-out/paper" : out;
        return bench::runPaper(options);
    }
    options.out = out.empty() ? "bench-out/scale" : out;
    return bench::runScale(options);
}
