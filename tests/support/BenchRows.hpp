#pragma once
// A row of the bench's quality table, as `slabcast-bench quality` writes it and --quality-ladder
// (QualityLadder::fromBenchJson) reads it: one raw 8-bit setting of a backend (variant), its speed-up
// over the accurate render and its error against the reference in display counts.

#include <string>

#include <nlohmann/json.hpp>

namespace slabcast::testing {

inline nlohmann::json benchRow(const std::string& variant, int scale, int planeStep, double speedup,
                               double meanCounts, double maxCounts = 10, double psnrDb = 40,
                               bool onFront = true) {
    return {{"variant", variant},
            {"encoding", "raw"},
            {"bits", 8},
            {"scale", scale},
            {"plane_step", planeStep},
            {"speedup", speedup},
            {"on_front", onFront},
            {"error", {{"mean_abs_counts", meanCounts}, {"max_counts", maxCounts}, {"psnr_db", psnrDb}}}};
}

}  // namespace slabcast::testing
