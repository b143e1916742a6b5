// slabcast-bench scale: how a cast's cost grows with the planes per slab (N), with the image size
// (256 to 2048 square, as Mpixels an eye) and with the volume size (the phantom on coarser and finer grids),
// per backend, every cache off. Prints each sweep with the local exponent between neighbouring points (d log
// ms / d log x; 1 is linear), fits one exponent per sweep by least squares on log-log, writes scale.json,
// scale.csv and scale.png (log-log, one panel a sweep). Where the local exponent leaves 1, the table
// says so; server/app-bench/README.md explains the measured bends (fixed per-pair costs at small sizes,
// reading a larger footprint of each plane from memory at large volumes). Then the reading-room
// table: 512, 1024 and 2048 per eye, straight and rotated, N = 9 and 45, each pixel's cost against
// 512's. --sweeps planes,image,volume,reading-room runs only those (default: all).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "BenchClock.hpp"
#include "BenchCommands.hpp"
#include "BenchRenderers.hpp"
#include "BenchSteps.hpp"
#include "Gnuplot.hpp"
#include "app-render/Benchmark.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::bench {

namespace {

struct Point {
    double x = 0;  // N, pixels a side, or voxels (millions)
    double ms = 0;
};

// Least squares of log ms on log x: the exponent k of ms ~ x^k.
double fitExponent(const std::vector<Point>& points) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double n = static_cast<double>(points.size());
    for (const Point& p : points) {
        const double lx = std::log(p.x), ly = std::log(p.ms);
        sx += lx;
        sy += ly;
        sxx += lx * lx;
        sxy += lx * ly;
    }
    const double d = n * sxx - sx * sx;
    return d != 0 ? (n * sxy - sx * sy) / d : 0;
}

struct Sweep {
    std::string name;   // "planes", "image", "volume"
    std::string xName;  // the x axis
    std::vector<Point> points;
};

proto::Result<double> medianMs(render::Renderer& renderer, int id, const proto::View& v,
                               const app::BenchLimits& limits) {
    auto r = app::benchmarkView(renderer, id, v, false, limits);
    if (!r) {
        return r.error();
    }
    return r->medianMs;
}

void printSweep(const std::string& label, const Sweep& s, double exponent) {
    std::printf("\n| %s: %s | ms a pair | pairs/s | local exponent |\n|---|---|---|---|\n", label.c_str(),
                s.xName.c_str());
    for (std::size_t i = 0; i < s.points.size(); ++i) {
        const Point& p = s.points[i];
        std::string local = "";
        if (i > 0) {
            const Point& q = s.points[i - 1];
            char buf[48];
            const double k = std::log(p.ms / q.ms) / std::log(p.x / q.x);
            std::snprintf(buf, sizeof buf, "%.2f%s", k, std::fabs(k - 1) > 0.25 ? " (not linear)" : "");
            local = buf;
        }
        std::printf("| %g | %.2f | %.1f | %s |\n", p.x, p.ms, 1000 / p.ms, local.c_str());
    }
    std::printf("# %s %s: fitted exponent %.2f (ms ~ %s^k)\n", label.c_str(), s.name.c_str(), exponent,
                s.xName.c_str());
}

// The reading-room table: 512, 1024 and 2048 per eye, straight and rotated (20/15 degrees, the
// issue's), N = 9 and 45, with the cost a pixel against 512's (1.00 is linear in pixels). Few pairs
// at the large sizes, so that it ends in bounded time (2048 rotated at N = 45 is a few pairs/s).
bool readingRoomTable(render::Renderer& renderer, int id, const volume::Volume& vol, bool quick,
                      double seconds, const std::string& label, nlohmann::json& out) {
    const std::vector<int> sizes = quick ? std::vector<int>{32, 64} : std::vector<int>{512, 1024, 2048};
    std::printf(
        "\n| %s: per eye | view | N | ms a pair | pairs/s | ns a pixel | a pixel's cost against %d's | CPU "
        "ms a "
        "pair | CPU ns a pixel | its cost against %d's |\n"
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        label.c_str(), sizes.front(), sizes.front());
    nlohmann::json rows = nlohmann::json::array();
    for (const bool rotated : {false, true}) {
        for (const int planes : {9, 45}) {
            double firstNs = 0, firstCpuNs = 0;
            for (const int size : sizes) {
                proto::View v = app::paperSlabView(proto::View::defaults(), vol.spacingMm.z, planes, false,
                                                   proto::ProjectionMode::Mip);
                v.rotation = rotated ? proto::View::Rotation{20, 15} : proto::View::Rotation{0, 0};
                v.image.width = v.image.height = size;
                const double scale = double(size) / sizes.front();
                const app::BenchLimits limits{.maxPairs = quick ? 3 : std::max(5, int(40 / (scale * scale))),
                                              .maxSeconds = seconds * 2,
                                              .warmupPairs = 1};
                const double c0 = cpuSeconds();
                auto r = app::benchmarkView(renderer, id, v, false, limits);
                if (!r) {
                    std::fprintf(stderr, "slabcast-bench scale: %s\n", r.error().message.c_str());
                    return false;
                }
                const double* ms = &r->medianMs;
                // Process CPU over every pair it rendered (its warm-up too): a loaded machine's other
                // work stretches the wall time, less the CPU time.
                const double cpuMs = 1000 * (cpuSeconds() - c0) / (r->pairs + limits.warmupPairs);
                const double ns = *ms * 1e6 / (2.0 * size * size), cpuNs = cpuMs * 1e6 / (2.0 * size * size);
                firstNs = firstNs > 0 ? firstNs : ns;
                firstCpuNs = firstCpuNs > 0 ? firstCpuNs : cpuNs;
                std::printf("| %d | %s | %d | %.2f | %.1f | %.2f | %.2f | %.2f | %.2f | %.2f |\n", size,
                            rotated ? "rotated" : "straight", planes, *ms, 1000 / *ms, ns, ns / firstNs,
                            cpuMs, cpuNs, cpuNs / firstCpuNs);
                std::fflush(stdout);
                rows.push_back({{"size", size},
                                {"rotated", rotated},
                                {"planes", planes},
                                {"ms_per_pair", *ms},
                                {"cpu_ms_per_pair", cpuMs}});
            }
        }
    }
    out["reading_room"] = rows;
    return true;
}

bool wanted(const CommonOptions& o, const std::string& sweep) {
    return o.sweeps.empty() || std::find(o.sweeps.begin(), o.sweeps.end(), sweep) != o.sweeps.end();
}

}  // namespace

int runScale(CommonOptions o) {
    std::vector<int> planeCounts = {1, 3, 9, 15, 21, 33, 45, 65, 97};
    std::vector<int> imageSizes = {256, 512, 1024, 2048};
    std::vector<std::string> volumes = {"phantom:128x128x25", "phantom:256x256x50", "phantom:512x512x100",
                                        "phantom:768x768x150"};
    if (o.quick) {
        planeCounts = {1, 3, 9};
        imageSizes = {32, 64};
        volumes = {"phantom:32x32x8", "phantom:64x64x16"};
        o.secondsPerCell = std::min(o.secondsPerCell, 0.05);
        o.volume = o.volume == "phantom" ? "phantom:64x64x16" : o.volume;
    }
    if (!wanted(o, "planes")) {
        planeCounts.clear();
    }
    if (!wanted(o, "image")) {
        imageSizes.clear();
    }
    if (!wanted(o, "volume")) {
        volumes.clear();
    }
    const int baseSize = o.quick ? 48 : std::min(o.size, 512);
    const std::shared_ptr<const volume::Volume> loaded = loadBenchVolume("scale", o.volume);
    if (!loaded) {
        return 2;
    }
    const volume::Volume& vol = *loaded;
    const std::vector<std::string> labels = o.backends.empty() ? defaultBackendLabels() : o.backends;
    const app::BenchLimits limits{
        .maxPairs = o.quick ? 3 : 40, .maxSeconds = o.secondsPerCell * 2, .warmupPairs = 1};
    std::printf("# slabcast-bench scale: %s, mip, stereo, caches off; base %dx%d per eye, N = 9\n",
                o.volume.c_str(), baseSize, baseSize);
    const std::filesystem::path dir = o.out;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    std::ofstream csv(dir / "scale.csv");
    csv << "backend,sweep,x,ms_per_pair\n";
    nlohmann::json out = nlohmann::json::array();
    std::string panels[3];
    int series = 0;
    const int failed = forEachReadyRenderer(
        "scale", labels, o.glApi, loaded, [&](const std::string& label, BenchRenderer& made, int id) -> int {
            std::printf("\n## %s: %s\n", label.c_str(), made.renderer->name().c_str());
            auto viewOf = [&](const volume::Volume& v, int planes, int size) {
                proto::View view = app::paperSlabView(proto::View::defaults(), v.spacingMm.z, planes, false,
                                                      proto::ProjectionMode::Mip);
                view.image.width = view.image.height = size;
                return view;
            };
            std::vector<Sweep> sweeps = {
                {"planes", "N", {}}, {"image", "Mpixels an eye", {}}, {"volume", "Mvoxels", {}}};
            for (int n : planeCounts) {
                auto ms = medianMs(*made.renderer, id, viewOf(vol, n, baseSize), limits);
                if (!ms) {
                    std::fprintf(stderr, "slabcast-bench scale: %s\n", ms.error().message.c_str());
                    return 1;
                }
                sweeps[0].points.push_back({double(n), *ms});
            }
            for (int size : imageSizes) {
                auto ms = medianMs(*made.renderer, id, viewOf(vol, 9, size), limits);
                if (!ms) {
                    std::fprintf(stderr, "slabcast-bench scale: %s\n", ms.error().message.c_str());
                    return 1;
                }
                sweeps[1].points.push_back({double(size) * size / 1e6, *ms});
            }
            for (const std::string& source : volumes) {
                auto other = volume::loadVolume(source);
                if (!other) {
                    std::fprintf(stderr, "slabcast-bench scale: %s\n", other.error().message.c_str());
                    return 1;
                }
                // A fresh renderer per grid, so that only one volume is resident at a time.
                auto fresh = makeBenchRenderer(label, o.glApi, {});
                if (!fresh) {
                    std::fprintf(stderr, "slabcast-bench scale: %s\n", fresh.error().message.c_str());
                    return 1;
                }
                auto otherId = fresh->renderer->addVolume(*other);
                if (!otherId) {
                    std::printf("# %s %s: skipped: %s\n", label.c_str(), source.c_str(),
                                otherId.error().message.c_str());
                    continue;
                }
                auto ms = medianMs(*fresh->renderer, *otherId, viewOf(**other, 9, baseSize), limits);
                if (!ms) {
                    std::fprintf(stderr, "slabcast-bench scale: %s\n", ms.error().message.c_str());
                    return 1;
                }
                const double mvox = double((*other)->dims.x) * (*other)->dims.y * (*other)->dims.z / 1e6;
                sweeps[2].points.push_back({mvox, *ms});
            }
            nlohmann::json b = {{"backend", label}, {"renderer", made.renderer->name()}};
            if (wanted(o, "reading-room") &&
                !readingRoomTable(*made.renderer, id, vol, o.quick, o.secondsPerCell, label, b)) {
                return 1;
            }
            ++series;
            for (std::size_t s = 0; s < sweeps.size(); ++s) {
                if (sweeps[s].points.empty()) {
                    continue;
                }
                const double k = fitExponent(sweeps[s].points);
                printSweep(label, sweeps[s], k);
                nlohmann::json pts = nlohmann::json::array();
                const std::filesystem::path dat = dir / ("scale-" + label + "-" + sweeps[s].name + ".dat");
                std::ofstream d(dat);
                for (const Point& p : sweeps[s].points) {
                    pts.push_back({{"x", p.x}, {"ms_per_pair", p.ms}});
                    csv << label << "," << sweeps[s].name << "," << p.x << "," << p.ms << "\n";
                    d << p.x << " " << p.ms << "\n";
                }
                b[sweeps[s].name] = {{"points", pts}, {"exponent", k}};
                char title[96];
                std::snprintf(title, sizeof title, "%s (k = %.2f)", label.c_str(), k);
                panels[s] += std::string(panels[s].empty() ? "" : ", ") + "'" + dat.string() +
                             "' using 1:2 with linespoints lw 2 pt 7 lc " + std::to_string(series) +
                             " title '" + title + "'";
            }
            out.push_back(b);
            std::fflush(stdout);
            return 0;
        });
    if (failed != 0) {
        return failed;
    }
    std::ofstream(dir / "scale.json") << nlohmann::json{{"bench", "scale"},
                                                        {"volume", o.volume},
                                                        {"base_image", baseSize},
                                                        {"quick", o.quick},
                                                        {"backends", out}}
                                             .dump(2)
                                      << "\n";
    const std::string script =
        "set multiplot layout 1,3 title 'slabcast: ms a stereo pair (mip, caches off), log-log'\n"
        "set logscale xy\nset grid\nset key top left\nset ylabel 'ms a pair'\n"
        "set xlabel 'planes per slab N'\nplot " +
        panels[0] + "\nset xlabel 'image Mpixels an eye (N = 9)'\nplot " + panels[1] +
        "\nset xlabel 'volume Mvoxels (N = 9)'\nplot " + panels[2] + "\nunset multiplot\n";
    if (planeCounts.empty() || imageSizes.empty() || volumes.empty()) {
        std::printf("# wrote %s/scale.json, scale.csv (no plot: not every sweep ran)\n",
                    dir.string().c_str());
        return 0;
    }
    return reportWritten("scale", dir, "scale.png", plotWithGnuplot(dir / "scale.png", script));
}

}  // namespace slabcast::bench
