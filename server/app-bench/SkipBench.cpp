// slabcast-bench skip: what the cpu backend's brick skip (RenderOptions::brickSkip) gains, per
// volume, mode (mip, minip), view (straight, rotated 20/15 degrees) and N (9, 45): the share of the
// (vector, pass) pairs it skipped, and pairs/s with and without it, the two alternating render by
// render in one run (medians), every cache off. Each cell also checks that both give the same
// images, and gives the share of samples a per-ray skip could skip at most (RaySkipShare.hpp: what
// bounds a GL shader's skip). Prints one table; writes skip.json into the output folder.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "BenchClock.hpp"
#include "BenchCommands.hpp"
#include "RaySkipShare.hpp"
#include "app-render/Benchmark.hpp"
#include "render/cpu/CpuRenderer.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::bench {

namespace {

double median(std::vector<double> v) {
    if (v.empty()) {
        return 0;
    }
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Cell {
    double share = 0;                      // of the (vector, pass) pairs decided on, skipped
    double plainMs = 0, skipMs = 0;        // wall, medians
    double plainCpuMs = 0, skipCpuMs = 0;  // CPU time of all threads, medians (steadier on a loaded machine)
    int rounds = 0;
    bool identical = true;
};

// One cell: a warm-up of each, then rounds of (plain, skip) until the time is up (at least 3).
proto::Result<Cell> measure(render::cpu::CpuRenderer& renderer, int id, const proto::View& v, double seconds,
                            int maxRounds) {
    const render::RenderOptions plainOptions{.useProjectionCache = false, .brickSkip = false};
    const render::RenderOptions skipOptions{.useProjectionCache = false, .brickSkip = true};
    Cell cell;
    render::RenderStats stats;
    auto plain = renderer.render(id, v, plainOptions);
    if (!plain) {
        return plain.error();
    }
    auto skipped = renderer.render(id, v, skipOptions, &stats);
    if (!skipped) {
        return skipped.error();
    }
    cell.identical =
        plain->left.pixels == skipped->left.pixels && plain->right.pixels == skipped->right.pixels;
    cell.share = stats.passesTested > 0 ? double(stats.passesSkipped) / double(stats.passesTested) : 0.0;
    std::vector<double> plainMs, skipMs, plainCpu, skipCpu;
    const double end = nowSeconds() + seconds;
    while (cell.rounds < maxRounds && (cell.rounds < 3 || nowSeconds() < end)) {
        for (const bool skip : {false, true}) {
            const double t0 = nowSeconds(), c0 = cpuSeconds();
            auto r = renderer.render(id, v, skip ? skipOptions : plainOptions);
            if (!r) {
                return r.error();
            }
            (skip ? skipMs : plainMs).push_back(1000 * (nowSeconds() - t0));
            (skip ? skipCpu : plainCpu).push_back(1000 * (cpuSeconds() - c0));
        }
        ++cell.rounds;
    }
    cell.plainMs = median(plainMs);
    cell.plainCpuMs = median(plainCpu);
    cell.skipCpuMs = median(skipCpu);
    cell.skipMs = median(skipMs);
    return cell;
}

}  // namespace

int runSkip(const SkipOptions& o) {
    nlohmann::json rows = nlohmann::json::array();
    std::printf(
        "# slabcast-bench skip: cpu, %dx%d per eye, stereo, caches off, brick skip off and on "
        "alternating (median of each)\n\n",
        o.size, o.size);
    std::printf(
        "| volume | mode | view | N | passes skipped | pairs/s without | pairs/s with | gain | CPU ms "
        "without | CPU ms with | CPU gain | same images | per-ray skippable (16x16x8 bricks) |\n"
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|\n");
    for (const std::string& source : o.volumes) {
        auto loaded = volume::loadVolume(source);
        if (!loaded) {
            std::fprintf(stderr, "slabcast-bench skip: %s\n", loaded.error().message.c_str());
            return 2;
        }
        render::cpu::CpuRenderer renderer;
        auto id = renderer.addVolume(*loaded);
        if (!id) {
            std::fprintf(stderr, "slabcast-bench skip: %s\n", id.error().message.c_str());
            return 1;
        }
        for (const auto mode : {proto::ProjectionMode::Mip, proto::ProjectionMode::MinIp}) {
            for (const bool rotated : {false, true}) {
                for (const int planes : {9, 45}) {
                    proto::View v = app::paperSlabView(proto::View::defaults(), (*loaded)->spacingMm.z,
                                                       planes, false, mode);
                    v.rotation = rotated ? proto::View::Rotation{20, 15} : proto::View::Rotation{0, 0};
                    v.image.width = v.image.height = o.size;
                    auto cell = measure(renderer, *id, v, o.secondsPerCell, o.maxRounds);
                    if (!cell) {
                        std::fprintf(stderr, "slabcast-bench skip: %s\n", cell.error().message.c_str());
                        return 1;
                    }
                    // Every 4th ray of each row and column of the left eye.
                    const RaySkipShare perRay = raySkipShare(**loaded, v, 4);
                    const std::string modeName(proto::projectionModeName(mode));
                    const char* view = rotated ? "rotated 20/15" : "straight";
                    std::printf(
                        "| %s | %s | %s | %d | %.1f %% | %.1f | %.1f | %.2fx | %.2f | %.2f | %.2fx | %s | "
                        "%.1f %% |\n",
                        source.c_str(), modeName.c_str(), view, planes, 100 * cell->share,
                        1000 / cell->plainMs, 1000 / cell->skipMs, cell->plainMs / cell->skipMs,
                        cell->plainCpuMs, cell->skipCpuMs, cell->plainCpuMs / cell->skipCpuMs,
                        cell->identical ? "yes" : "NO", 100 * perRay.skippable);
                    std::fflush(stdout);
                    rows.push_back({{"volume", source},
                                    {"mode", modeName},
                                    {"view", view},
                                    {"planes", planes},
                                    {"share_skipped", cell->share},
                                    {"ms_without", cell->plainMs},
                                    {"ms_with", cell->skipMs},
                                    {"cpu_ms_without", cell->plainCpuMs},
                                    {"cpu_ms_with", cell->skipCpuMs},
                                    {"rounds", cell->rounds},
                                    {"identical", cell->identical},
                                    {"per_ray_skippable", perRay.skippable}});
                    if (!cell->identical) {
                        std::fprintf(stderr, "slabcast-bench skip: the images differ with the skip\n");
                        return 1;
                    }
                }
            }
        }
    }
    std::error_code ec;
    std::filesystem::create_directories(o.out, ec);
    std::ofstream(o.out / "skip.json")
        << nlohmann::json{{"bench", "skip"}, {"size", o.size}, {"cells", rows}}.dump(2) << "\n";
    std::printf("# wrote %s/skip.json\n", o.out.string().c_str());
    return 0;
}

}  // namespace slabcast::bench
