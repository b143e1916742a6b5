#pragma once
// Small generated volumes for render tests: deterministic, so a failure reproduces.

#include <cstdint>
#include <memory>

#include "volume/Volume.hpp"

namespace slabcast::testvol {

// Every voxel the same value.
inline std::shared_ptr<volume::Volume> uniformVolume(glm::ivec3 dims, glm::dvec3 spacing, int16_t hu) {
    auto v = std::make_shared<volume::Volume>();
    v->dims = dims;
    v->spacingMm = spacing;
    v->hu.assign(v->voxelCount(), hu);
    v->name = "uniform";
    return v;
}

// Pseudo-random values in [lo, hi] from a fixed-seed LCG, so the volume has structure at every scale.
inline std::shared_ptr<volume::Volume> randomVolume(glm::ivec3 dims, glm::dvec3 spacing, int lo = -1000,
                                                    int hi = 1000, uint32_t seed = 12345) {
    auto v = uniformVolume(dims, spacing, 0);
    uint32_t s = seed;
    for (auto& x : v->hu) {
        s = s * 1664525u + 1013904223u;
        x = static_cast<int16_t>(lo + static_cast<int>((s >> 8) % static_cast<uint32_t>(hi - lo + 1)));
    }
    v->name = "random";
    return v;
}

// A dark volume with one bright cube of side `half*2+1` voxels centred on voxel `centre`.
inline std::shared_ptr<volume::Volume> blobVolume(glm::ivec3 dims, glm::dvec3 spacing, glm::ivec3 centre,
                                                  int half, int16_t background = -1000,
                                                  int16_t bright = 1000) {
    auto v = uniformVolume(dims, spacing, background);
    for (int k = centre.z - half; k <= centre.z + half; ++k) {
        for (int j = centre.y - half; j <= centre.y + half; ++j) {
            for (int i = centre.x - half; i <= centre.x + half; ++i) {
                if (i >= 0 && j >= 0 && k >= 0 && i < dims.x && j < dims.y && k < dims.z) {
                    v->hu[v->index(i, j, k)] = bright;
                }
            }
        }
    }
    v->name = "blob";
    return v;
}

}  // namespace slabcast::testvol
