#pragma once
// A CT volume in slabcast's canonical grid: int16 HU values, i fastest, then j, then k, with i running
// to the patient's left, j to posterior and k to superior (LPS). Loaders permute and flip whatever the
// file holds into this order. Immutable once loaded; shared (shared_ptr<const Volume>) by every
// renderer and session, so any thread may read it.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "slabcast/proto/Geometry.hpp"

namespace slabcast::volume {

struct Volume {
    glm::ivec3 dims{0};
    glm::dvec3 spacingMm{1.0};
    glm::dvec3 originLpsMm{0.0};  // patient position of voxel (0, 0, 0)'s centre, when the file says
    std::vector<int16_t> hu;      // dims.x * dims.y * dims.z values
    std::string name;             // a display name with no patient identifiers
    std::string modality = "CT";

    std::size_t index(int i, int j, int k) const {
        return (static_cast<std::size_t>(k) * dims.y + j) * dims.x + i;
    }
    int16_t at(int i, int j, int k) const { return hu[index(i, j, k)]; }
    std::size_t voxelCount() const { return static_cast<std::size_t>(dims.x) * dims.y * dims.z; }
    proto::VolumeShape shape() const { return {dims, spacingMm}; }
};

}  // namespace slabcast::volume
