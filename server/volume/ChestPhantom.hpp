#pragma once
// The built-in default volume: a deterministic synthetic chest CT shaped like the reference paper's
// lung screening case (512 x 512 x 100 voxels of 0.7 x 0.7 x 2.5 mm by default). Same options, same
// voxels, on every machine.

#include <cstdint>

#include <glm/glm.hpp>

#include "volume/Volume.hpp"

namespace slabcast::volume {

struct PhantomOptions {
    glm::ivec3 dims{512, 512, 100};
    glm::dvec3 spacingMm{0.7, 0.7, 2.5};
    uint32_t seed = 1;
    double noiseHu = 20;  // standard deviation of the scanner-like noise
};

Volume makeChestPhantom(const PhantomOptions& options = {});

}  // namespace slabcast::volume
