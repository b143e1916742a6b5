// slabcast-bench paper: the reference paper's Table 1 (pairs/s for N = 1 to 45, MIP and averaging)
// and Table 2 (with and without rotation) per backend, beside the paper's own numbers
// (app::paperTables, the same code as slabcast-render --bench-tables), and its pre-render figure:
// "if we precalculate all of these stereo image pairs for a case, it would take less than a minute
// on the GPU card versus more than 20 minutes on the CPU card" -- every axial slab position (one a
// slice) at each of Table 1's six slab sizes, rendered here back to back with every cache off.
// Writes paper.json, paper.csv and table1.png.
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

constexpr int PRERENDER_SIZES[] = {1, 9, 15, 21, 33, 45};  // Table 1's rows

struct Prerender {
    int planes = 0;
    int positions = 0;
    double seconds = 0;
};

// Every slab centre from the first slice to the last, one slice apart, at `planes` planes (the
// paper's 3 planes a slice), MIP, straight.
proto::Result<Prerender> prerender(render::Renderer& renderer, int volumeId, const volume::Volume& vol,
                                   const proto::View& base, int planes, int maxPositions) {
    Prerender p{planes};
    const double sz = vol.spacingMm.z;
    const int positions = std::min(vol.dims.z, maxPositions);
    const double start = nowSeconds();
    for (int k = 0; k < positions; ++k) {
        proto::View v = app::paperSlabView(base, sz, planes, false, proto::ProjectionMode::Mip);
        v.slab.centerMm = (k - (vol.dims.z - 1) / 2.0) * sz;
        auto pair = renderer.render(volumeId, v, {.useProjectionCache = false});
        if (!pair) {
            return pair.error();
        }
        ++p.positions;
    }
    p.seconds = nowSeconds() - start;
    return p;
}

}  // namespace

int runPaper(CommonOptions o) {
    if (o.quick) {
        quickSizes(o, "phantom:128x128x24", 64);
    }
    const std::shared_ptr<const volume::Volume> loaded = loadBenchVolume("paper", o.volume);
    if (!loaded) {
        return 2;
    }
    const volume::Volume& vol = *loaded;
    const std::vector<std::string> labels = o.backends.empty() ? defaultBackendLabels() : o.backends;
    proto::View base = proto::View::defaults();
    base.image.width = base.image.height = o.size;
    const app::BenchLimits limits{
        .maxPairs = o.quick ? 3 : 60, .maxSeconds = o.secondsPerCell * 2, .warmupPairs = 1};

    std::printf("# slabcast-bench paper: %s (%dx%dx%d, %.2fx%.2fx%.2f mm), %dx%d per eye, stereo\n",
                o.volume.c_str(), vol.dims.x, vol.dims.y, vol.dims.z, vol.spacingMm.x, vol.spacingMm.y,
                vol.spacingMm.z, o.size, o.size);
    std::printf(
        "# The paper: 512x512x100 lung CT, GPU and CPU of 2008; these are pairs/s with every cache off.\n");
    nlohmann::json backends = nlohmann::json::array();
    const std::filesystem::path dir = o.out;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    std::ofstream csv(dir / "paper.csv");
    csv << "backend,planes,paper_gpu,paper_cpu,mip,mip_rotated,mean,mean_rotated,window_only\n";
    std::string plots;
    int series = 0;
    const int failed = forEachReadyRenderer(
        "paper", labels, o.glApi, loaded, [&](const std::string& label, BenchRenderer& made, int id) -> int {
            std::printf("\n## %s: %s\n", label.c_str(), made.renderer->name().c_str());
            auto tables = app::paperTables(*made.renderer, id, vol.spacingMm.z, base, limits);
            if (!tables) {
                std::fprintf(stderr, "slabcast-bench paper: %s\n", tables.error().message.c_str());
                return 1;
            }
            const std::filesystem::path dat = dir / ("table1-" + label + ".dat");
            std::ofstream d(dat);
            for (const auto& row : (*tables)["rows"]) {
                auto num = [](const nlohmann::json& v) { return v.is_null() ? std::string("") : v.dump(); };
                csv << label << "," << row["planes"] << "," << num(row["paper_gpu"]) << ","
                    << num(row["paper_cpu"]) << "," << row["mip"] << "," << row["mip_rotated"] << ","
                    << row["mean"] << "," << row["mean_rotated"] << "," << row["window_only"] << "\n";
                d << row["planes"] << " " << row["mip"] << " " << row["mean"] << " " << row["mip_rotated"]
                  << "\n";
            }
            std::printf("\n| pre-render, %s | positions | seconds | pairs/s |\n|---|---|---|---|\n",
                        label.c_str());
            nlohmann::json pre = nlohmann::json::array();
            double total = 0;
            int totalPairs = 0;
            for (int planes : PRERENDER_SIZES) {
                auto p = prerender(*made.renderer, id, vol, base, planes, o.quick ? 4 : 100000);
                if (!p) {
                    std::fprintf(stderr, "slabcast-bench paper: %s\n", p.error().message.c_str());
                    return 1;
                }
                total += p->seconds;
                totalPairs += p->positions;
                std::printf("| N = %-2d | %d | %.2f | %.1f |\n", planes, p->positions, p->seconds,
                            p->positions / p->seconds);
                pre.push_back({{"planes", planes}, {"positions", p->positions}, {"seconds", p->seconds}});
            }
            std::printf("| all six sizes | %d | **%.1f** | %.1f |\n", totalPairs, total, totalPairs / total);
            std::printf("# the paper: under 60 s on its GPU, over 1200 s on its CPU (512x512x100)\n");
            std::fflush(stdout);
            backends.push_back({{"backend", label},
                                {"renderer", made.renderer->name()},
                                {"tables", *tables},
                                {"prerender", {{"sizes", pre}, {"pairs", totalPairs}, {"seconds", total}}}});
            ++series;
            plots += ", '" + dat.string() + "' using 1:2 with linespoints lw 2 pt 7 lc " +
                     std::to_string(series + 2) + " title '" + label + " mip', '" + dat.string() +
                     "' using 1:3 with linespoints dt 2 pt 6 lc " + std::to_string(series + 2) + " title '" +
                     label + " mean'";
            return 0;
        });
    if (failed != 0) {
        return failed;
    }
    {
        std::ofstream paperDat(dir / "table1-paper.dat");
        paperDat << "1 103.3 NaN\n9 20.1 1.3\n15 13.2 0.8\n21 10.1 0.5\n33 6.6 0.3\n45 5.0 0.2\n";
    }
    const std::string paperDat = (dir / "table1-paper.dat").string();
    const std::string script =
        "set title 'Table 1: stereo pairs/s against planes per slab (the paper vs slabcast, " +
        std::to_string(o.size) + "x" + std::to_string(o.size) + " per eye, " + o.volume +
        ")'\nset xlabel 'planes per slab (N)'\nset ylabel 'stereo pairs per second'\nset logscale y\nset "
        "grid\n"
        "set key outside right\nplot '" +
        paperDat + "' using 1:2 with linespoints lw 2 pt 5 lc 1 title 'paper GPU (2008)', '" + paperDat +
        "' using 1:3 with linespoints lw 2 pt 4 lc 2 title 'paper CPU (2008)'" + plots + "\n";
    std::ofstream(dir / "paper.json") << nlohmann::json{{"bench", "paper"},
                                                        {"volume", o.volume},
                                                        {"dims", {vol.dims.x, vol.dims.y, vol.dims.z}},
                                                        {"image", {o.size, o.size}},
                                                        {"quick", o.quick},
                                                        {"backends", backends}}
                                             .dump(2)
                                      << "\n";
    return reportWritten("paper", dir, "table1.png", plotWithGnuplot(dir / "table1.png", script));
}

}  // namespace slabcast::bench
