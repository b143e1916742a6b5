#pragma once
// What every renderer does around its own cast: the checks of a view before it (the geometry of
// proto/GEOMETRY.md, the image's size and bits) and the finish of a pair after it (parallax 0
// copies the one eye cast; the stats). Errors name the renderer, e.g. "cpu renderer: image ...".

#include <string>

#include "render/Renderer.hpp"
#include "slabcast/proto/Geometry.hpp"

namespace slabcast::render {

// The view's geometry for a volume, refused (TooLarge, OutOfRange) when the image is outside
// 1..maxImageSide a side or its bits are not 8 or 16. limitNote, if given, is appended to the size
// error (e.g. " of <the GL renderer's name>").
proto::Result<proto::StereoGeometry> checkedGeometry(const std::string& renderer, const proto::View& view,
                                                     const proto::VolumeShape& volume, int maxImageSide,
                                                     const std::string& limitNote = {});

// Copies the left eye into the right one for parallax 0 and fills stats (when given).
void finishPair(const proto::StereoGeometry& g, bool fromProjectionCache, StereoPair& pair,
                RenderStats* stats);

}  // namespace slabcast::render
