#pragma once
// Canonicalisation: every loader describes what it read as a FileGrid (the voxels in the file's own
// order and where each file axis points in the patient's LPS frame), and toCanonical() permutes and
// flips it into slabcast's canonical grid (Volume.hpp: i to Left, j to Posterior, k to Superior).
// Axes within MAX_AXIS_DEVIATION_DEG of a patient axis are accepted; anything more oblique is refused
// (ErrorCode::Unsupported) rather than resampled, because resampling would silently blur the data.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "slabcast/proto/Result.hpp"
#include "volume/Volume.hpp"

namespace slabcast::volume {

inline constexpr double MAX_AXIS_DEVIATION_DEG = 3.0;

struct FileGrid {
    glm::ivec3 dims{0};                     // file axis 0 fastest in hu
    std::array<glm::dvec3, 3> stepLpsMm{};  // patient displacement (LPS, mm) of one step along each file axis
    glm::dvec3 originLpsMm{0.0};            // patient position of the file's voxel (0, 0, 0) centre
    std::vector<int16_t> hu;                // dims.x * dims.y * dims.z values, file order
};

// Which patient axis (0 = L, 1 = P, 2 = S) each file axis runs along, and whether it runs backwards.
struct AxisMapping {
    std::array<int, 3> patientAxis{0, 1, 2};
    std::array<bool, 3> reversed{false, false, false};
};

// Angle in degrees between step and the nearest patient axis (0 for an axis-aligned step).
double deviationFromAxisDeg(const glm::dvec3& step);

// The mapping, or Unsupported (oblique, naming the axis and its angle) / CorruptData (a zero or
// repeated axis). `file` only names the source in errors.
proto::Result<AxisMapping> mapAxes(const std::array<glm::dvec3, 3>& stepLpsMm, const std::string& file);

// Permutes and flips grid into the canonical order; name and modality are left for the caller.
proto::Result<Volume> toCanonical(FileGrid&& grid, const std::string& file);

}  // namespace slabcast::volume
