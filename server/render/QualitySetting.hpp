#pragma once
// An interactive quality setting: how a pair is made cheaper than the accurate one while a reader
// drags. Two knobs change the cast itself and so apply to every backend: the image is rendered at
// 1/scale of the view's size per side (the client upscales, bilinearly), and only every planeStep-th
// plane of the slab is cast (samples_per_slice / planeStep). A third, refineCounts, is the cpu
// backend's adaptive refinement: the image stays full size, a grid of every scale-th pixel is cast,
// and only pixels whose grid neighbours differ by more than refineCounts display counts are cast
// exactly, the rest interpolated (RenderOptions::refineScale, refineCounts). A fourth, slicePlanes,
// is the cpu backend's slice knots: each slice the slab reads is sampled once and the planes between
// are reconstructed from those samples (RenderOptions::slicePlanes). A fifth, windowCulled, is the
// cpu backend's window culling of mip and minip casts (RenderOptions::windowCulled). The server's adaptive
// ladder (session/QualityLadder.hpp) and slabcast-bench (server/app-bench) apply settings through
// applySetting and renderOptions, so the setting the bench measured is the setting the server
// renders. Plain data.

#include <optional>
#include <string>
#include <string_view>

#include <algorithm>

#include "render/Renderer.hpp"
#include "slabcast/proto/View.hpp"

namespace slabcast::render {

struct QualitySetting {
    int scale = 1;             // 1, 2 or 4
    int planeStep = 1;         // 1 .. 8
    int refineCounts = 0;      // 0: off (scale shrinks the image); 1 .. 255: refined at scale (cpu only)
    bool slicePlanes = false;  // slice knots: each slice sampled once (cpu only, cpu/SliceKnots.hpp)
    // Window culling: skip the planes the window cannot show (cpu mip and minip casts; exact in
    // display counts, but not cacheable: RenderOptions::windowCulled). A knot cast does not cull;
    // mip with falloff culls with or without it.
    bool windowCulled = false;

    bool accurate() const { return scale == 1 && planeStep == 1 && !slicePlanes && !windowCulled; }
    bool refines() const { return refineCounts > 0 && scale > 1; }
    // The image sent is 1/sentScale of the view's size in each direction (a refined setting renders
    // at its scale but sends the full size: applySetting).
    int sentScale() const { return refines() ? 1 : std::max(1, scale); }
    bool operator==(const QualitySetting&) const = default;
};

// "scale 2, planes 1/3" or "refine 1/2 at 8 counts" (", slice knots"): for tables and logs.
// name(): "s2p3", or "s2r8" (and "s2r8p2" with a plane step), with "k" after it for slice knots
// ("s1p1k", "s4r8k") or "w" for window culling ("s1p1w", "s4r8w"), for keys and files.
std::string describe(const QualitySetting& setting);
std::string name(const QualitySetting& setting);

// The setting a name() names ("s4r16", "s2p3", "s1p1k"), within the knobs' ranges (scale 1, 2 or 4;
// plane step 1 .. 8; counts 1 .. 255, with a scale of 2 or 4); nullopt for anything else. name() of
// the result gives the name back.
std::optional<QualitySetting> parseName(std::string_view text);

// The view rendered for `view` at `setting`: its image size divided by scale (at least 1 pixel;
// refined settings keep the view's size), its samples per slice divided by planeStep (kept within
// the schema's minimum).
proto::View applySetting(const proto::View& view, const QualitySetting& setting);

// `base` with the setting's refinement (RenderOptions::refineScale, refineCounts) set.
RenderOptions renderOptions(const QualitySetting& setting, RenderOptions base = {});

}  // namespace slabcast::render
