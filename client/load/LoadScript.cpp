#include "LoadScript.hpp"

#include <cmath>

namespace slabcast::load {

namespace {

constexpr long PHASE = 40;  // commands per phase of the reading-room script

// A triangle wave in [0, 1] with the given period: drags go back and forth.
double triangle(long i, long period) {
    const double x = static_cast<double>(i % period) / static_cast<double>(period);
    return x < 0.5 ? 2 * x : 2 - 2 * x;
}

}  // namespace

const std::vector<std::string>& scriptNames() {
    static const std::vector<std::string> names = {"reading-room", "wl-drag", "slab-scroll", "rotate",
                                                   "static"};
    return names;
}

nlohmann::json scriptView(const ScriptOptions& o, long index) {
    double level = -600;
    double width = 1500;
    double center = 0;
    double thickness = o.thicknessMm;
    double yDeg = 0;
    std::string mode = "mip";
    const auto phase = o.name == "reading-room" ? (index / PHASE) % 5 : 0;
    const std::string part =
        o.name == "reading-room"
            ? std::vector<std::string>{"wl-drag", "slab-scroll", "thickness", "rotate", "mode"}[phase]
            : o.name;
    // The single-part scripts never revisit a state (a benchmark must not be served from the server's
    // cache of recent pairs); the reading-room script drags back and forth like a hand does.
    const bool sweep = o.name != "reading-room";
    if (sweep && part == "wl-drag") {
        level = -800 + std::fmod(static_cast<double>(index) * 1.37, 600.0);
        width = 800 + std::fmod(static_cast<double>(index) * 2.91, 1200.0);
    } else if (sweep && part == "slab-scroll") {
        center = -60 + std::fmod(static_cast<double>(index) * 0.173, 120.0);
    } else if (sweep && part == "rotate") {
        yDeg = -180 + std::fmod(static_cast<double>(index) * 0.37, 360.0);
    } else if (part == "wl-drag") {
        level = -800 + 600 * triangle(index, PHASE);
        width = 800 + 1200 * triangle(index + PHASE / 4, PHASE);
    } else if (part == "slab-scroll") {
        center = -60 + 120 * triangle(index, 2 * PHASE);
    } else if (part == "thickness") {
        thickness = 2 + 58 * triangle(index, PHASE);
    } else if (part == "rotate") {
        yDeg = -30 + 60 * triangle(index, PHASE);
    } else if (part == "mode") {
        mode = std::vector<std::string>{"mip", "minip", "mean"}[(index / 8) % 3];
        level = mode == "minip" ? -900 : -600;
    }
    return {{"window", {{"level", level}, {"width", width}}},
            {"slab",
             {{"center_mm", center}, {"thickness_mm", thickness}, {"samples_per_slice", o.samplesPerSlice}}},
            {"rotation", {{"x_deg", 0}, {"y_deg", yDeg}}},
            {"mode", mode},
            {"image", {{"width", o.width}, {"height", o.height}, {"bits", o.bits}}}};
}

}  // namespace slabcast::load
