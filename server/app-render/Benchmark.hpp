#pragma once
// Render benchmarks: a view rendered repeatedly (both eyes, read back) after a warm-up, timed per
// pair; medians, not means, because the machines are shared and noisy. Bounded in pairs and seconds.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "render/Renderer.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::app {

struct BenchLimits {
    int maxPairs = 200;
    double maxSeconds = 5;
    int warmupPairs = 2;
};

struct BenchResult {
    int pairs = 0;
    double medianMs = 0;
    double p10Ms = 0;
    double p90Ms = 0;
    double pairsPerS() const { return medianMs > 0 ? 1000.0 / medianMs : 0; }
};

// windowOnly=false: every pair cast anew with every cache off. windowOnly=true: each pair changes
// only the window level (alternating by a few HU), through the cached projection.
proto::Result<BenchResult> benchmarkView(render::Renderer& renderer, int volumeId, const proto::View& view,
                                         bool windowOnly, const BenchLimits& limits);

// A sequence of views (say, the ones a slabcast-load run sends), each cast anew with every cache
// off, in an order that samples the whole list evenly, round again until the limits; warm-up on the
// first. Since the views differ in
// cost, pairsPerS here is pairs over their total time (what streaming them back to back would
// reach), and the median is reported beside it. The CPU time a pair compares with the server's
// (slabcast-load reports it from /metrics): the difference is what streaming costs.
struct SequenceResult {
    int pairs = 0;
    int distinctViews = 0;
    double totalMs = 0;
    double medianMs = 0;
    double cpuMs = 0;     // process CPU time over the timed pairs, every thread (llvmpipe's too)
    double encodeMs = 0;  // with an encoding: the time spent encoding (in totalMs too)
    double bytes = 0;     // with an encoding: both eyes' payload bytes, summed over the pairs
    double pairsPerS() const { return totalMs > 0 ? 1000.0 * pairs / totalMs : 0; }
};
// With `encoding`, each pair's eyes (one for a mono view) are encoded after its render, on the same
// thread, as the server's encoder does: the CPU time then counts the encode too (its wall time is
// not overlapped with the next render, as the server's is).
proto::Result<SequenceResult> benchmarkViews(render::Renderer& renderer, int volumeId,
                                             const std::vector<proto::View>& views, const BenchLimits& limits,
                                             std::optional<proto::Encoding> encoding = std::nullopt);

nlohmann::json benchToJson(const BenchResult& result);

// The view of one cell of the paper's tables: `base` with a slab of `planes` planes at the paper's 3
// planes per slice (thickness planes * sz / 3; on its case 45 planes are 15 slices of 2.5 mm), the
// given mode, and either no rotation or the benchmarks' rotation of (20, 30) degrees.
proto::View paperSlabView(const proto::View& base, double sliceSpacingMm, int planes, bool rotated,
                          proto::ProjectionMode mode);

// The reference paper's Tables 1 and 2 next to this renderer: N = 1..45 planes, MIP and mean, with
// and without rotation, plus window-only re-maps at each N. Prints a table to stdout and returns it
// as JSON.
proto::Result<nlohmann::json> paperTables(render::Renderer& renderer, int volumeId, double sliceSpacingMm,
                                          const proto::View& base, const BenchLimits& limits);

}  // namespace slabcast::app
