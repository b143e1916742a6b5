#include "render/ReferenceRenderer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include "render/RenderChecks.hpp"

namespace slabcast::render {

using proto::Eye;
using proto::ProjectionMode;

ReferenceRenderer::ReferenceRenderer(int threads)
    : mThreads(threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency())) {}

proto::Result<int> ReferenceRenderer::addVolume(std::shared_ptr<const volume::Volume> volume) {
    if (!volume || volume->voxelCount() == 0 || volume->hu.size() != volume->voxelCount()) {
        return proto::makeError(proto::ErrorCode::CorruptData,
                                "reference renderer: empty or inconsistent volume");
    }
    for (const auto& [id, v] : mVolumes) {
        if (v == volume) {
            return id;
        }
    }
    const int id = static_cast<int>(mVolumes.size()) + 1;
    mVolumes[id] = std::move(volume);
    return id;
}

double ReferenceRenderer::sample(const volume::Volume& vol, const glm::dvec3& pMm) {
    const glm::dvec3 c = vol.shape().continuousIndex(pMm);
    int i0[3], i1[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
        const double hi = vol.dims[a] - 1;
        const double x = std::clamp(c[a], 0.0, hi);
        const double fl = std::floor(x);
        i0[a] = static_cast<int>(fl);
        i1[a] = std::min(i0[a] + 1, vol.dims[a] - 1);
        f[a] = x - fl;
    }
    auto at = [&](int i, int j, int k) { return static_cast<double>(vol.at(i, j, k)); };
    const double c00 = at(i0[0], i0[1], i0[2]) * (1 - f[0]) + at(i1[0], i0[1], i0[2]) * f[0];
    const double c10 = at(i0[0], i1[1], i0[2]) * (1 - f[0]) + at(i1[0], i1[1], i0[2]) * f[0];
    const double c01 = at(i0[0], i0[1], i1[2]) * (1 - f[0]) + at(i1[0], i0[1], i1[2]) * f[0];
    const double c11 = at(i0[0], i1[1], i1[2]) * (1 - f[0]) + at(i1[0], i1[1], i1[2]) * f[0];
    const double c0 = c00 * (1 - f[1]) + c10 * f[1];
    const double c1 = c01 * (1 - f[1]) + c11 * f[1];
    return c0 * (1 - f[2]) + c1 * f[2];
}

double ReferenceRenderer::pixelValue(const volume::Volume& vol, const proto::StereoGeometry& g,
                                     const proto::View& view, Eye eye, int u, int v) {
    const proto::EyeRays& rays = g.eye(eye);
    const glm::dvec3 screen = rays.screenPointMm(u, v);
    const proto::SlabPlanes& planes = g.planes;
    const double level = view.window.level;
    const double width = view.window.width;

    double best = view.mode == ProjectionMode::MinIp ? std::numeric_limits<double>::infinity() : 0.0;
    double weightedSum = 0, weightSum = 0;
    int firstValid = -1;
    for (int n = planes.firstInside; n <= planes.lastInside; ++n) {
        const auto p = proto::crossPlane(rays.eyeMm, screen, planes.planeZMm(n));
        if (!p || !g.volume.contains(*p)) {
            continue;
        }
        const double hu = sample(vol, *p);
        switch (view.mode) {
            case ProjectionMode::Mip:
                best = std::max(best, planes.weight(n) * proto::displayValue(hu, level, width));
                break;
            case ProjectionMode::MinIp:
                best = std::min(best, proto::displayValue(hu, level, width));
                break;
            case ProjectionMode::Mean: {
                // Weights relative to the first valid plane: the normalisation cancels them, and this
                // keeps sum w from underflowing to 0 (0/0) when b t is large.
                if (firstValid < 0) {
                    firstValid = n;
                }
                const double w = std::exp(-planes.falloffPerPlane * (n - firstValid));
                weightedSum += w * hu;
                weightSum += w;
                break;
            }
        }
        if (firstValid < 0) {
            firstValid = n;
        }
    }
    if (firstValid < 0) {
        return 0.0;
    }
    if (view.mode == ProjectionMode::Mean) {
        return proto::displayValue(weightedSum / weightSum, level, width);
    }
    return best;
}

proto::Result<StereoPair> ReferenceRenderer::render(int volumeId, const proto::View& view,
                                                    const RenderOptions&, RenderStats* stats) {
    const auto it = mVolumes.find(volumeId);
    if (it == mVolumes.end()) {
        return proto::makeError(proto::ErrorCode::UnknownVolume,
                                "reference renderer: no volume with id " + std::to_string(volumeId));
    }
    const volume::Volume& vol = *it->second;
    auto geometry = proto::stereoGeometry(view, vol.shape());
    if (!geometry) {
        return geometry.error();
    }
    const proto::StereoGeometry& g = *geometry;
    const int w = view.image.width, h = view.image.height;

    StereoPair pair;
    for (GreyImage* img : {&pair.left, &pair.right}) {
        img->width = w;
        img->height = h;
        img->bits = view.image.bits;
        img->pixels.assign(static_cast<std::size_t>(w) * h, 0);
    }
    const int eyes = g.monoscopic ? 1 : 2;
    auto renderRows = [&](int first, int step) {
        for (int e = 0; e < eyes; ++e) {
            GreyImage& img = e == 0 ? pair.left : pair.right;
            for (int v = first; v < h; v += step) {
                for (int u = 0; u < w; ++u) {
                    const double x = pixelValue(vol, g, view, static_cast<Eye>(e), u, v);
                    img.pixels[static_cast<std::size_t>(v) * w + u] =
                        static_cast<uint16_t>(proto::quantize(x, view.image.bits));
                }
            }
        }
    };
    const int threads = std::min(mThreads, h);
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) {
        pool.emplace_back(renderRows, t, threads);
    }
    renderRows(0, threads);
    for (auto& t : pool) {
        t.join();
    }
    finishPair(g, false, pair, stats);
    return pair;
}

}  // namespace slabcast::render
