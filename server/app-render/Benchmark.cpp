#include "app-render/Benchmark.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <numeric>
#include <vector>

#include <sys/resource.h>

#include "slabcast/payload/ImageEncoder.hpp"

namespace slabcast::app {

namespace {

using Clock = std::chrono::steady_clock;

double percentile(std::vector<double> v, double q) {
    if (v.empty()) {
        return 0;
    }
    std::sort(v.begin(), v.end());
    const std::size_t i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
    return v[std::min(i, v.size() - 1)];
}

double processCpuMs() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return 1e3 * (static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
                  static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6);
}

// The paper's frame rates (stereo pairs per second, Quadro FX 1100): Table 1 GPU and CPU columns;
// Table 2's rotation column equals the GPU column. VTK: the measurement of VTK 9.1's GPU
// ray-cast mapper on this machine's Mesa (only N = 1, 9, 45 were measured).
struct PaperRow {
    int planes;
    double gpu;
    double cpu;  // < 0: not reported
    double vtk;  // < 0: not measured
};
constexpr PaperRow PAPER_ROWS[] = {{1, 103.3, -1, 26}, {3, 44.4, -1, -1},   {5, 33.7, -1, -1},
                                   {9, 20.1, 1.3, 19}, {15, 13.2, 0.8, -1}, {21, 10.1, 0.5, -1},
                                   {33, 6.6, 0.3, -1}, {45, 5.0, 0.2, 8}};

std::string cell(double v) {
    if (v < 0) {
        return "-";
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", v);
    return buf;
}

}  // namespace

namespace {

// Does nothing with a rendered pair.
struct KeepNothing {
    proto::Result<void> operator()(const payload::StereoPair& /*pair*/, bool /*mono*/) const { return {}; }
};

// Warms up on viewAt(0), then renders viewAt(i) for i = 0, 1, ... until the limits, timing each
// pair with `after(pair, mono)` (milliseconds, in order); cpuMs, if given, gets the process CPU time
// of the timed pairs.
template <class ViewAt, class After = KeepNothing>
proto::Result<std::vector<double>> timeRenders(render::Renderer& renderer, int volumeId,
                                               const render::RenderOptions& options,
                                               const BenchLimits& limits, ViewAt viewAt,
                                               double* cpuMs = nullptr, After after = {}) {
    for (int i = 0; i < limits.warmupPairs; ++i) {
        if (auto pair = renderer.render(volumeId, viewAt(0), options); !pair) {
            return pair.error();
        }
    }
    std::vector<double> ms;
    const double cpuStart = processCpuMs();
    const auto start = Clock::now();
    for (int i = 0; i < limits.maxPairs; ++i) {
        const proto::View& v = viewAt(i);
        const auto t0 = Clock::now();
        auto pair = renderer.render(volumeId, v, options);
        if (!pair) {
            return pair.error();
        }
        if (auto done = after(*pair, v.stereo.parallaxDeg == 0); !done) {
            return done.error();
        }
        const auto t1 = Clock::now();
        ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        if (std::chrono::duration<double>(t1 - start).count() > limits.maxSeconds && ms.size() >= 3) {
            break;
        }
    }
    if (cpuMs) {
        *cpuMs = processCpuMs() - cpuStart;
    }
    return ms;
}

}  // namespace

proto::Result<BenchResult> benchmarkView(render::Renderer& renderer, int volumeId, const proto::View& view,
                                         bool windowOnly, const BenchLimits& limits) {
    render::RenderOptions options;
    options.useProjectionCache = windowOnly;
    proto::View v = view;
    auto ms = timeRenders(renderer, volumeId, options, limits, [&](int i) -> const proto::View& {
        if (windowOnly) {
            v.window.level = view.window.level + ((i % 2) ? 7.0 : -7.0);  // a window/level drag
        }
        return v;
    });
    if (!ms) {
        return ms.error();
    }
    BenchResult r;
    r.pairs = static_cast<int>(ms->size());
    r.medianMs = percentile(*ms, 0.5);
    r.p10Ms = percentile(*ms, 0.1);
    r.p90Ms = percentile(*ms, 0.9);
    return r;
}

proto::Result<SequenceResult> benchmarkViews(render::Renderer& renderer, int volumeId,
                                             const std::vector<proto::View>& views, const BenchLimits& limits,
                                             std::optional<proto::Encoding> encoding) {
    if (views.empty()) {
        return proto::makeError(proto::ErrorCode::BadMessage, "no views to benchmark");
    }
    // Visit the views in a golden-ratio stride, so that a run cut short by the time limit still
    // samples the whole list evenly (a sweep's views differ in cost from one end to the other).
    const std::size_t n = views.size();
    std::size_t stride =
        std::max<std::size_t>(1, static_cast<std::size_t>(0.6180339887 * static_cast<double>(n)));
    while (std::gcd(stride, n) != 1) {
        ++stride;
    }
    double cpuMs = 0;
    SequenceResult r;
    payload::ImageEncoder encoder;
    // The server's encoder thread's work for a final pair: both eyes, or the left one of a mono view.
    auto encode = [&](const payload::StereoPair& pair, bool mono) -> proto::Result<void> {
        if (!encoding) {
            return {};
        }
        const auto t0 = Clock::now();
        for (const payload::GreyImage* eye : {&pair.left, &pair.right}) {
            auto bytes = encoder.encode(*eye, *encoding, 85);
            if (!bytes) {
                return bytes.error();
            }
            r.bytes += static_cast<double>(bytes->bytes.size());
            if (mono) {
                break;
            }
        }
        r.encodeMs += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
        return {};
    };
    auto ms = timeRenders(
        renderer, volumeId, render::RenderOptions{.useProjectionCache = false}, limits,
        [&](int i) -> const proto::View& { return views[(static_cast<std::size_t>(i) * stride) % n]; },
        &cpuMs, encode);
    if (!ms) {
        return ms.error();
    }
    r.cpuMs = cpuMs;
    r.pairs = static_cast<int>(ms->size());
    r.distinctViews = static_cast<int>(std::min(ms->size(), n));
    for (double m : *ms) {
        r.totalMs += m;
    }
    r.medianMs = percentile(*ms, 0.5);
    return r;
}

nlohmann::json benchToJson(const BenchResult& r) {
    return {{"pairs", r.pairs},
            {"pairs_per_s", r.pairsPerS()},
            {"ms_per_pair", r.medianMs},
            {"ms_p10", r.p10Ms},
            {"ms_p90", r.p90Ms}};
}

proto::View paperSlabView(const proto::View& base, double sliceSpacingMm, int planes, bool rotated,
                          proto::ProjectionMode mode) {
    proto::View v = base;
    v.slab.samplesPerSlice = 3;
    v.slab.thicknessMm = planes * sliceSpacingMm / 3.0;
    v.mode = mode;
    v.rotation = rotated ? proto::View::Rotation{20, 30} : proto::View::Rotation{0, 0};
    return v;
}

proto::Result<nlohmann::json> paperTables(render::Renderer& renderer, int volumeId, double sliceSpacingMm,
                                          const proto::View& base, const BenchLimits& limits) {
    nlohmann::json rows = nlohmann::json::array();
    std::printf("| N  | paper GPU | paper CPU | VTK 9.1 | mip | mip rot | mean | mean rot | window-only |\n");
    std::printf("|----|-----------|-----------|---------|-----|---------|------|----------|-------------|\n");
    for (const PaperRow& row : PAPER_ROWS) {
        nlohmann::json out = {{"planes", row.planes}, {"paper_gpu", row.gpu}};
        out["paper_cpu"] = row.cpu < 0 ? nlohmann::json() : nlohmann::json(row.cpu);
        out["vtk"] = row.vtk < 0 ? nlohmann::json() : nlohmann::json(row.vtk);
        double cells[5] = {0, 0, 0, 0, 0};
        int c = 0;
        for (auto mode : {proto::ProjectionMode::Mip, proto::ProjectionMode::Mean}) {
            for (bool rotated : {false, true}) {
                const proto::View v = paperSlabView(base, sliceSpacingMm, row.planes, rotated, mode);
                auto r = benchmarkView(renderer, volumeId, v, false, limits);
                if (!r) {
                    return r.error();
                }
                cells[c++] = r->pairsPerS();
            }
        }
        const proto::View flat =
            paperSlabView(base, sliceSpacingMm, row.planes, false, proto::ProjectionMode::Mip);
        auto w = benchmarkView(renderer, volumeId, flat, true, limits);
        if (!w) {
            return w.error();
        }
        cells[4] = w->pairsPerS();
        out["mip"] = cells[0];
        out["mip_rotated"] = cells[1];
        out["mean"] = cells[2];
        out["mean_rotated"] = cells[3];
        out["window_only"] = cells[4];
        rows.push_back(out);
        std::printf("| %-2d | %9s | %9s | %7s | %s | %s | %s | %s | %s |\n", row.planes,
                    cell(row.gpu).c_str(), cell(row.cpu).c_str(), cell(row.vtk).c_str(),
                    cell(cells[0]).c_str(), cell(cells[1]).c_str(), cell(cells[2]).c_str(),
                    cell(cells[3]).c_str(), cell(cells[4]).c_str());
        std::fflush(stdout);
    }
    return nlohmann::json{{"renderer", renderer.name()}, {"rows", rows}};
}

}  // namespace slabcast::app
