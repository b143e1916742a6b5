#include "render/RenderChecks.hpp"

namespace slabcast::render {

proto::Result<proto::StereoGeometry> checkedGeometry(const std::string& renderer, const proto::View& view,
                                                     const proto::VolumeShape& volume, int maxImageSide,
                                                     const std::string& limitNote) {
    auto geometry = proto::stereoGeometry(view, volume);
    if (!geometry) {
        return geometry.error();
    }
    const int w = view.image.width, h = view.image.height;
    if (w < 1 || h < 1 || w > maxImageSide || h > maxImageSide) {
        return proto::makeError(proto::ErrorCode::TooLarge, renderer + ": image " + std::to_string(w) + "x" +
                                                                std::to_string(h) + " outside 1.." +
                                                                std::to_string(maxImageSide) + limitNote);
    }
    if (view.image.bits != 8 && view.image.bits != 16) {
        return proto::makeError(proto::ErrorCode::OutOfRange, renderer + ": image.bits must be 8 or 16");
    }
    return geometry;
}

void finishPair(const proto::StereoGeometry& g, bool fromProjectionCache, StereoPair& pair,
                RenderStats* stats) {
    if (g.monoscopic) {
        pair.right.pixels = pair.left.pixels;
    }
    if (stats) {
        stats->fromProjectionCache = fromProjectionCache;
        stats->planesCast = g.planes.empty() ? 0 : g.planes.lastInside - g.planes.firstInside + 1;
        stats->eyesCast = g.monoscopic ? 1 : 2;
    }
}

}  // namespace slabcast::render
