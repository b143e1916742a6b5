#include "slabcast/proto/Geometry.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace slabcast::proto {

bool VolumeShape::contains(glm::dvec3 pMm) const {
    const glm::dvec3 half = extentMm() * 0.5;
    return std::abs(pMm.x) <= half.x && std::abs(pMm.y) <= half.y && std::abs(pMm.z) <= half.z;
}

double SlabPlanes::weight(int n) const {
    return std::exp(-falloffPerPlane * (n + 0.5));
}

double reduceDegrees(double deg) {
    double r = std::fmod(deg, 360.0);  // exact
    if (r >= 180.0) {
        r -= 360.0;
    } else if (r < -180.0) {
        r += 360.0;
    }
    return r;
}

namespace {

// sin and cos of an angle in degrees, exact at multiples of 90 so that 90 and 180 degree views are
// exact axis permutations rather than off by 1e-16 (which would tilt planes by a hair).
void sinCosDegrees(double deg, double& s, double& c) {
    const double r = reduceDegrees(deg);
    if (r == 0.0) {
        s = 0, c = 1;
    } else if (r == 90.0) {
        s = 1, c = 0;
    } else if (r == -90.0) {
        s = -1, c = 0;
    } else if (r == -180.0) {
        s = 0, c = -1;
    } else {
        const double rad = r * (M_PI / 180.0);
        s = std::sin(rad);
        c = std::cos(rad);
    }
}

}  // namespace

glm::dmat3 rotationMatrix(double xDeg, double yDeg) {
    double sx, cx, sy, cy;
    sinCosDegrees(xDeg, sx, cx);
    sinCosDegrees(yDeg, sy, cy);
    // GLM is column-major: glm::dmat3(col0, col1, col2).
    const glm::dmat3 rx(glm::dvec3(1, 0, 0), glm::dvec3(0, cx, sx), glm::dvec3(0, -sx, cx));
    const glm::dmat3 ry(glm::dvec3(cy, 0, -sy), glm::dvec3(0, 1, 0), glm::dvec3(sy, 0, cy));
    return ry * rx;
}

SlabPlanes slabPlanes(const View& view, const VolumeShape& volume) {
    SlabPlanes p;
    const double sz = volume.spacingMm.z;
    p.thicknessMm = view.slab.thicknessMm.value_or(sz);
    const double wanted = std::round(p.thicknessMm * view.slab.samplesPerSlice / sz);
    // Clamped before the cast so that absurd ratios cannot overflow int; stereoGeometry refuses them.
    p.count = static_cast<int>(std::clamp(wanted, 1.0, double(MAX_SLAB_PLANES) + 1.0));
    p.stepMm = p.thicknessMm / p.count;
    p.firstZMm = view.slab.centerMm - p.thicknessMm / 2 + 0.5 * p.stepMm;
    p.falloffPerPlane = view.depthFalloffPerMm * p.stepMm;
    // Planes with |z| <= nz sz / 2 can meet the box.
    const double half = volume.extentMm().z / 2;
    const double lo = std::ceil((-half - p.firstZMm) / p.stepMm);
    const double hi = std::floor((half - p.firstZMm) / p.stepMm);
    p.firstInside = static_cast<int>(std::clamp(lo, 0.0, double(p.count)));
    p.lastInside = static_cast<int>(std::clamp(hi, -1.0, double(p.count - 1)));
    // Rounding at the boundary: re-check the end planes against the exact test.
    while (p.firstInside <= p.lastInside && std::abs(p.planeZMm(p.firstInside)) > half) {
        ++p.firstInside;
    }
    while (p.lastInside >= p.firstInside && std::abs(p.planeZMm(p.lastInside)) > half) {
        --p.lastInside;
    }
    while (p.firstInside > 0 && std::abs(p.planeZMm(p.firstInside - 1)) <= half) {
        --p.firstInside;
    }
    while (p.lastInside < p.count - 1 && std::abs(p.planeZMm(p.lastInside + 1)) <= half) {
        ++p.lastInside;
    }
    return p;
}

Result<StereoGeometry> stereoGeometry(const View& view, const VolumeShape& volume) {
    if (volume.dims.x < 1 || volume.dims.y < 1 || volume.dims.z < 1) {
        return makeError(ErrorCode::CorruptData, "volume has no voxels");
    }
    if (!(volume.spacingMm.x > 0 && volume.spacingMm.y > 0 && volume.spacingMm.z > 0)) {
        return makeError(ErrorCode::CorruptData, "volume spacing must be positive");
    }
    StereoGeometry g;
    g.volume = volume;
    g.planes = slabPlanes(view, volume);
    if (g.planes.count > MAX_SLAB_PLANES) {
        return makeError(ErrorCode::OutOfRange,
                         "view.slab gives " +
                             std::to_string(static_cast<long long>(std::round(
                                 g.planes.thicknessMm * view.slab.samplesPerSlice / volume.spacingMm.z))) +
                             " planes (thickness_mm * samples_per_slice / slice spacing); at most " +
                             std::to_string(MAX_SLAB_PLANES) + " are allowed");
    }
    g.slabCenterMm = view.slab.centerMm;
    g.rotation = rotationMatrix(view.rotation.xDeg, view.rotation.yDeg);
    g.monoscopic = view.stereo.parallaxDeg == 0.0;

    const glm::dvec3 ext = volume.extentMm();
    const double fx = std::max(ext.x, ext.y) / view.zoom;
    const double fy = fx * view.image.height / view.image.width;
    const double d = view.stereo.distanceMm;
    const double eyeX = d * std::tan(view.stereo.parallaxDeg * (M_PI / 180.0));

    // world = R (p - (0,0,c))  =>  p = R^T world + (0,0,c); R is orthonormal.
    const glm::dmat3 toVolume = glm::transpose(g.rotation);
    const glm::dvec3 centre(0, 0, view.slab.centerMm);
    const glm::dvec3 origin =
        toVolume * glm::dvec3(-fx / 2 + view.panMm[0], -fy / 2 + view.panMm[1], 0) + centre;
    const glm::dvec3 stepU = toVolume * glm::dvec3(fx / view.image.width, 0, 0);
    const glm::dvec3 stepV = toVolume * glm::dvec3(0, fy / view.image.height, 0);
    for (Eye e : {Eye::Left, Eye::Right}) {
        EyeRays& rays = g.eyes[static_cast<int>(e)];
        const double x = e == Eye::Left ? -eyeX : eyeX;
        rays.eyeMm = toVolume * glm::dvec3(x, 0, -d) + centre;
        rays.pixelOriginMm = origin;
        rays.pixelStepUMm = stepU;
        rays.pixelStepVMm = stepV;
    }
    return g;
}

std::optional<glm::dvec3> crossPlane(const glm::dvec3& eyeMm, const glm::dvec3& screenPointMm, double zMm) {
    const glm::dvec3 dir = screenPointMm - eyeMm;
    // Parallel: the ray's z change is negligible against its length (also catches dir == 0).
    if (!(std::abs(dir.z) > 1e-12 * glm::length(dir))) {
        return std::nullopt;
    }
    const double t = (zMm - eyeMm.z) / dir.z;
    if (!(t > 0)) {
        return std::nullopt;
    }
    return eyeMm + t * dir;
}

double displayValue(double hu, double level, double width) {
    const double x = (hu - level) / width + 0.5;
    if (!(x > 0)) {
        return 0;  // also NaN
    }
    return x < 1 ? x : 1;
}

int quantize(double x, int bits) {
    const double scale = bits == 16 ? 65535.0 : 255.0;
    if (!(x > 0)) {
        return 0;  // also NaN: never reaches an image
    }
    return static_cast<int>(std::lround(std::min(x, 1.0) * scale));
}

}  // namespace slabcast::proto
