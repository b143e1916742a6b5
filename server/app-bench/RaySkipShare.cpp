#include "RaySkipShare.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "render/ReferenceRenderer.hpp"
#include "slabcast/proto/Geometry.hpp"

namespace slabcast::bench {

namespace {

constexpr int BRICK_XY = 16, BRICK_Z = 8;

// Per brick, the extremes of its voxels and of the next voxel along each axis (the cell of a sample
// whose floor lies in the brick reads them).
struct BrickExtremes {
    int bx = 0, by = 0, bz = 0;
    std::vector<int16_t> lo, hi;

    explicit BrickExtremes(const volume::Volume& v)
        : bx((v.dims.x + BRICK_XY - 1) / BRICK_XY),
          by((v.dims.y + BRICK_XY - 1) / BRICK_XY),
          bz((v.dims.z + BRICK_Z - 1) / BRICK_Z) {
        const std::size_t n = static_cast<std::size_t>(bx) * by * bz;
        lo.assign(n, std::numeric_limits<int16_t>::max());
        hi.assign(n, std::numeric_limits<int16_t>::min());
        for (int k = 0; k < bz; ++k) {
            for (int j = 0; j < by; ++j) {
                for (int i = 0; i < bx; ++i) {
                    const std::size_t at = index(i, j, k);
                    for (int z = k * BRICK_Z; z <= std::min(v.dims.z - 1, (k + 1) * BRICK_Z); ++z) {
                        for (int y = j * BRICK_XY; y <= std::min(v.dims.y - 1, (j + 1) * BRICK_XY); ++y) {
                            for (int x = i * BRICK_XY; x <= std::min(v.dims.x - 1, (i + 1) * BRICK_XY); ++x) {
                                const int16_t h = v.at(x, y, z);
                                lo[at] = std::min(lo[at], h);
                                hi[at] = std::max(hi[at], h);
                            }
                        }
                    }
                }
            }
        }
    }
    std::size_t index(int i, int j, int k) const { return (static_cast<std::size_t>(k) * by + j) * bx + i; }
};

}  // namespace

RaySkipShare raySkipShare(const volume::Volume& vol, const proto::View& view, int stride) {
    RaySkipShare out;
    const auto geometry = proto::stereoGeometry(view, vol.shape());
    if (!geometry) {
        return out;
    }
    const BrickExtremes bricks(vol);
    const bool minip = view.mode == proto::ProjectionMode::MinIp;
    const proto::EyeRays& rays = geometry->eye(proto::Eye::Left);
    const proto::SlabPlanes& planes = geometry->planes;
    long long skippable = 0;
    for (int v = 0; v < view.image.height; v += stride) {
        for (int u = 0; u < view.image.width; u += stride) {
            const glm::dvec3 screen = rays.screenPointMm(u, v);
            double best =
                minip ? std::numeric_limits<double>::infinity() : -std::numeric_limits<double>::infinity();
            for (int n = planes.firstInside; n <= planes.lastInside; ++n) {
                const auto p = proto::crossPlane(rays.eyeMm, screen, planes.planeZMm(n));
                if (!p || !geometry->volume.contains(*p)) {
                    continue;
                }
                const glm::dvec3 c = vol.shape().continuousIndex(*p);
                int b[3];
                for (int a = 0; a < 3; ++a) {
                    const int i = static_cast<int>(std::floor(std::clamp(c[a], 0.0, vol.dims[a] - 1.0)));
                    b[a] = i / (a == 2 ? BRICK_Z : BRICK_XY);
                }
                const std::size_t at = bricks.index(b[0], b[1], b[2]);
                ++out.samples;
                if (minip ? bricks.lo[at] >= best : bricks.hi[at] <= best) {
                    ++skippable;  // this sample cannot change the ray's result
                    continue;
                }
                const double hu = render::ReferenceRenderer::sample(vol, *p);
                best = minip ? std::min(best, hu) : std::max(best, hu);
            }
        }
    }
    out.skippable = out.samples > 0 ? double(skippable) / double(out.samples) : 0.0;
    return out;
}

}  // namespace slabcast::bench
