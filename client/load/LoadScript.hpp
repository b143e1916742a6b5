#pragma once
// The scripted reading-room interaction slabcast-load replays: a window/level drag, a slab scroll, a
// thickness change, a rotation sweep and a mode switch, over and over. Command i sets every field the
// script touches, so the view after command i depends on i alone: clients replaying the same index
// must receive identical pairs, which is how wrong pairs are caught. The single-part scripts
// (wl-drag, slab-scroll, rotate) sweep without revisiting a state, for benchmarks. Pure; any thread.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace slabcast::load {

struct ScriptOptions {
    std::string name = "reading-room";  // reading-room | wl-drag | slab-scroll | rotate | static
    int width = 512;
    int height = 512;
    int bits = 8;
    double samplesPerSlice = 3;
    double thicknessMm = 20;
};

// The names --script accepts.
const std::vector<std::string>& scriptNames();

// The partial view of command `index` (0-based).
nlohmann::json scriptView(const ScriptOptions& options, long index);

}  // namespace slabcast::load
