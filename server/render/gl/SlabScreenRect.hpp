#pragma once
// The part of one eye's image whose rays can meet the slab: the GL cast rasterises only this
// rectangle (glScissor) and clears the rest to "no sample", so that zoomed-out, panned or rotated
// views where the volume covers a small part of the image do not run the shader for pixels that
// would sample nothing. Pure geometry in float64; any thread.

#include "slabcast/proto/Geometry.hpp"

namespace slabcast::render::gl {

// Pixels [x0, x1) x [y0, y1) of the image, row 0 at the top (as the cast's gl_FragCoord and
// glReadPixels count them).
struct PixelRect {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool empty() const { return x1 <= x0 || y1 <= y0; }
    long long pixels() const { return empty() ? 0 : static_cast<long long>(x1 - x0) * (y1 - y0); }
};

// Pixels outside the bounds the shader's float arithmetic may misplace a boundary by; the
// rectangle is widened by this much on each side.
inline constexpr int SLAB_RECT_MARGIN_PX = 2;

// A rectangle holding every pixel of a width x height image whose ray meets a plane of the slab
// inside the box (in front of the eye): the bounding box of the slab box's eight corners projected
// through the eye, widened by SLAB_RECT_MARGIN_PX and clipped to the image. Empty when the slab has
// no plane in the box; the whole image when a corner lies at or behind the eye (the projection is
// unbounded there) or the geometry is degenerate.
PixelRect slabScreenRect(const proto::StereoGeometry& g, proto::Eye eye, int width, int height);

}  // namespace slabcast::render::gl
