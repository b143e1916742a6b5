#pragma once
// An interactive quality setting: how a pair is made cheaper than the accurate one while a reader
// drags. Two knobs change the cast itself and so apply to every backend: the image is rendered at
// 1/scale of the view's size per side (the client upscales, bilinearly), and only every planeStep-th
// plane of the slab is cast (samples_per_slice / planeStep). The server's adaptive ladder
// (session/QualityLadder.hpp) and slabcast-bench (server/app-bench) apply settings through this one
// function, so the setting the bench measured is the setting the server renders. Plain data.

#include <string>

#include "slabcast/proto/View.hpp"

namespace slabcast::render {

struct QualitySetting {
    int scale = 1;      // 1, 2 or 4
    int planeStep = 1;  // 1 .. 8

    bool accurate() const { return scale == 1 && planeStep == 1; }
    bool operator==(const QualitySetting&) const = default;
};

// "scale 2, planes 1/3": for tables and logs. name(): "s2p3", for keys and files.
std::string describe(const QualitySetting& setting);
std::string name(const QualitySetting& setting);

// The view rendered for `view` at `setting`: its image size divided by scale (at least 1 pixel), its
// samples per slice divided by planeStep (kept within the schema's minimum).
proto::View applySetting(const proto::View& view, const QualitySetting& setting);

}  // namespace slabcast::render
