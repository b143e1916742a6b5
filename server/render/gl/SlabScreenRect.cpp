#include "render/gl/SlabScreenRect.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/glm.hpp>

namespace slabcast::render::gl {

PixelRect slabScreenRect(const proto::StereoGeometry& g, proto::Eye eye, int width, int height) {
    const PixelRect whole{0, 0, width, height};
    if (g.planes.empty()) {
        return PixelRect{};
    }
    const proto::EyeRays& rays = g.eye(eye);
    // Pixel (u, v) looks along d(f) = (origin - eye) + fx stepU + fy stepV with f = (u, v) + 0.5, as
    // the shader does. A point q (relative to the eye) is seen at f = (a, b) / t where
    // q = a stepU + b stepV + t (origin - eye), and it is in front of the eye when t > 0.
    const glm::dmat3 basis(rays.pixelStepUMm, rays.pixelStepVMm, rays.pixelOriginMm - rays.eyeMm);
    const double det = glm::determinant(basis);
    const double scale = glm::length(basis[0]) * glm::length(basis[1]) * glm::length(basis[2]);
    if (!std::isfinite(det) || !(std::abs(det) > 1e-12 * scale)) {
        return whole;
    }
    const glm::dmat3 toScreen = glm::inverse(basis);
    const glm::dvec3 half = g.volume.extentMm() * 0.5;
    const double zs[2] = {g.planes.planeZMm(g.planes.firstInside), g.planes.planeZMm(g.planes.lastInside)};
    double loX = std::numeric_limits<double>::infinity(), hiX = -loX, loY = loX, hiY = -loX;
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 p((corner & 1) ? half.x : -half.x, (corner & 2) ? half.y : -half.y, zs[corner >> 2]);
        const glm::dvec3 abt = toScreen * (p - rays.eyeMm);
        // A convex box whose corners are all in front of the eye lies in front of it (t is affine
        // in the point), and its image is the hull of the corners' images; otherwise it is unbounded.
        if (!(abt.z > 0.0)) {
            return whole;
        }
        const double fx = abt.x / abt.z, fy = abt.y / abt.z;
        if (!std::isfinite(fx) || !std::isfinite(fy)) {
            return whole;
        }
        loX = std::min(loX, fx);
        hiX = std::max(hiX, fx);
        loY = std::min(loY, fy);
        hiY = std::max(hiY, fy);
    }
    // Pixel u's centre is at f = u + 0.5: the pixels whose centres lie in [lo, hi], widened.
    auto first = [](double lo, int size) {
        const double u = std::floor(lo - 0.5) - SLAB_RECT_MARGIN_PX;
        return static_cast<int>(std::clamp(u, 0.0, static_cast<double>(size)));
    };
    auto end = [](double hi, int size) {
        const double u = std::ceil(hi - 0.5) + SLAB_RECT_MARGIN_PX + 1;
        return static_cast<int>(std::clamp(u, 0.0, static_cast<double>(size)));
    };
    PixelRect r{first(loX, width), first(loY, height), end(hiX, width), end(hiY, height)};
    return r.empty() ? PixelRect{} : r;
}

}  // namespace slabcast::render::gl
