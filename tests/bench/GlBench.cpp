// slabcast-gl-bench: stereo pairs per second of the GL renderer, as in the reference paper's Tables 1
// and 2 (N = 1 ... 45 planes, 512 x 512 per eye, both eyes cast and read back), for mip and mean,
// with and without rotation, plus the window/level-only rate from the projection cache.
//
// Usage: slabcast-gl-bench [--gl auto|egl|osmesa] [--volume phantom] [--runs 5] [--min-seconds 0.3]
//                          [--planes 1,3,5,9,15,21,33,45] [--pairs K] [--only mip|mean] [--no-window]
//                          [--parallax 1]
// Each number is the median over --runs runs; a run renders repeatedly for at least --min-seconds.
#include <algorithm>
#include <thread>
#include <vector>

#include "BenchCommon.hpp"
#include "render/RendererFactory.hpp"
#include "volume/VolumeLoader.hpp"

using namespace slabcast;
using proto::ProjectionMode;

namespace {

double gCpuRate = 0;  // pairs per CPU-second of the last pairsPerSecond()
int gFixedPairs = 0;  // --pairs: a fixed count per run (for perf stat), instead of a minimum time

// Median pairs/s of `runs` runs of at least minSeconds each; next(i) gives the i-th view.
template <class Next>
double pairsPerSecond(render::Renderer& r, int id, int runs, double minSeconds,
                      const render::RenderOptions& o, Next next) {
    std::vector<double> rates, cpuRates;
    int i = 0;
    // One warm-up render: llvmpipe compiles the shader variant on first use.
    if (auto p = r.render(id, next(i++), o); !p) {
        std::fprintf(stderr, "render: %s\n", p.error().message.c_str());
        std::exit(1);
    }
    for (int run = 0; run < runs; ++run) {
        const double t0 = bench::nowSeconds(), c0 = bench::cpuSeconds();
        int pairs = 0;
        double t1 = t0;
        while (gFixedPairs > 0 ? pairs < gFixedPairs : (t1 - t0 < minSeconds || pairs < 2)) {
            if (auto p = r.render(id, next(i++), o); !p) {
                std::fprintf(stderr, "render: %s\n", p.error().message.c_str());
                std::exit(1);
            }
            ++pairs;
            t1 = bench::nowSeconds();
        }
        rates.push_back(pairs / (t1 - t0));
        cpuRates.push_back(pairs / std::max(bench::cpuSeconds() - c0, 1e-9));
    }
    std::sort(rates.begin(), rates.end());
    std::sort(cpuRates.begin(), cpuRates.end());
    gCpuRate = cpuRates[cpuRates.size() / 2];
    return rates[rates.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    const std::string api = bench::argValue(argc, argv, "--gl", "auto");
    const std::string source = bench::argValue(argc, argv, "--volume", "phantom");
    const int runs = std::max(1, std::atoi(bench::argValue(argc, argv, "--runs", "5")));
    const double minSeconds = std::atof(bench::argValue(argc, argv, "--min-seconds", "0.3"));
    gFixedPairs = std::atoi(bench::argValue(argc, argv, "--pairs", "0"));
    const double parallaxDeg = std::atof(bench::argValue(argc, argv, "--parallax", "1"));  // 0: one eye cast
    const std::string only = bench::argValue(argc, argv, "--only", "");  // e.g. "mip": one column

    auto renderer =
        render::makeRenderer("gl", api, [](const std::string& s) { std::printf("# %s\n", s.c_str()); });
    if (!renderer) {
        std::fprintf(stderr, "slabcast-gl-bench: %s\n", renderer.error().message.c_str());
        return 2;
    }
    auto vol = volume::loadVolume(source);
    if (!vol) {
        std::fprintf(stderr, "slabcast-gl-bench: %s\n", vol.error().message.c_str());
        return 2;
    }
    render::Renderer& r = **renderer;
    auto id = r.addVolume(*vol);
    if (!id) {
        std::fprintf(stderr, "slabcast-gl-bench: %s\n", id.error().message.c_str());
        return 2;
    }
    const volume::Volume& v = **vol;
    std::printf("# %s; volume %s %dx%dx%d (%.2fx%.2fx%.2f mm); 512x512 per eye, parallax %g deg, 8 bits\n",
                r.name().c_str(), source.c_str(), v.dims.x, v.dims.y, v.dims.z, v.spacingMm.x, v.spacingMm.y,
                v.spacingMm.z, parallaxDeg);
    const double cores = std::max(1u, std::thread::hardware_concurrency());
    std::printf("# stereo pairs/s, median of %d runs of >= %.2f s, full casts (projection cache off)\n", runs,
                minSeconds);
    std::printf(
        "# each cell: wall-clock pairs/s / pairs per CPU-second x %.0f cores (the rate on an idle machine)\n",
        cores);
    std::printf("%4s %13s %13s %13s %13s\n", "N", "mip", "mip rot", "mean", "mean rot");
    const render::RenderOptions full{.useProjectionCache = false};
    std::vector<int> planeCounts;
    for (std::string list = bench::argValue(argc, argv, "--planes", "1,3,5,9,15,21,33,45"); !list.empty();) {
        const std::size_t comma = list.find(',');
        planeCounts.push_back(std::max(1, std::atoi(list.substr(0, comma).c_str())));
        list = comma == std::string::npos ? "" : list.substr(comma + 1);
    }
    for (int n : planeCounts) {
        std::printf("%4d", n);
        for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
            if (!only.empty() && only != proto::projectionModeName(mode)) {
                continue;
            }
            for (bool rotated : {false, true}) {
                if (!only.empty() && rotated) {
                    continue;
                }
                proto::View view = bench::slabView(v, n, rotated, mode);
                view.stereo.parallaxDeg = parallaxDeg;
                const double rate = pairsPerSecond(r, *id, runs, minSeconds, full, [&](int) { return view; });
                std::printf(" %6.1f/%6.1f", rate, gCpuRate * cores);
                std::fflush(stdout);
            }
        }
        std::printf("\n");
    }
    if (bench::hasFlag(argc, argv, "--no-window")) {
        return 0;
    }
    std::printf("# window/level-only changes (projection cache), N = 45\n");
    std::printf("%4s %13s %13s %13s %13s\n", "N", "mip", "mip rot", "mean", "mean rot");
    std::printf("%4d", 45);
    for (ProjectionMode mode : {ProjectionMode::Mip, ProjectionMode::Mean}) {
        for (bool rotated : {false, true}) {
            proto::View view = bench::slabView(v, 45, rotated, mode);
            const double rate = pairsPerSecond(r, *id, runs, minSeconds, {}, [&](int i) {
                view.window.level = -600 + (i % 50);
                return view;
            });
            std::printf(" %6.1f/%6.1f", rate, gCpuRate * cores);
            std::fflush(stdout);
        }
    }
    std::printf("\n");
    return 0;
}
