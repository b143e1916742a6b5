#include "render/QualitySetting.hpp"

#include <algorithm>

namespace slabcast::render {

std::string describe(const QualitySetting& s) {
    std::string out = s.refines() ? "refine 1/" + std::to_string(s.scale) + " at " +
                                        std::to_string(s.refineCounts) + " counts"
                                  : "scale 1/" + std::to_string(s.scale);
    if (s.planeStep > 1) {
        out += ", planes 1/" + std::to_string(s.planeStep);
    }
    if (s.slicePlanes) {
        out += ", slice knots";
    }
    return out;
}

std::string name(const QualitySetting& s) {
    const std::string knots = s.slicePlanes ? "k" : "";
    if (s.refines()) {
        return "s" + std::to_string(s.scale) + "r" + std::to_string(s.refineCounts) +
               (s.planeStep > 1 ? "p" + std::to_string(s.planeStep) : "") + knots;
    }
    return "s" + std::to_string(s.scale) + "p" + std::to_string(s.planeStep) + knots;
}

proto::View applySetting(const proto::View& view, const QualitySetting& s) {
    proto::View v = view;
    const int scale = s.refines() ? 1 : std::max(1, s.scale);
    v.image.width = std::max(1, view.image.width / scale);
    v.image.height = std::max(1, view.image.height / scale);
    if (s.planeStep > 1) {
        // 0.01 is the schema's least samples_per_slice (messages.json view.slab).
        v.slab.samplesPerSlice = std::max(0.01, view.slab.samplesPerSlice / s.planeStep);
    }
    return v;
}

RenderOptions renderOptions(const QualitySetting& s, RenderOptions base) {
    base.refineScale = s.refines() ? s.scale : 1;
    base.refineCounts = s.refines() ? s.refineCounts : 0;
    base.slicePlanes = s.slicePlanes;
    return base;
}

}  // namespace slabcast::render
