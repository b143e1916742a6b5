#include "volume/Orientation.hpp"

#include <cmath>
#include <cstddef>
#include <cstdio>

namespace slabcast::volume {

namespace {

constexpr const char* AXIS_FILE_NAMES[3] = {"i", "j", "k"};
constexpr const char* AXIS_PATIENT_NAMES[3] = {"left-right", "anterior-posterior", "inferior-superior"};

std::string formatDeg(double deg) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", deg);
    return buf;
}

int dominantAxis(const glm::dvec3& v) {
    const glm::dvec3 a = glm::abs(v);
    if (a.x >= a.y && a.x >= a.z) {
        return 0;
    }
    return a.y >= a.z ? 1 : 2;
}

}  // namespace

double deviationFromAxisDeg(const glm::dvec3& step) {
    const double len = glm::length(step);
    if (!(len > 0)) {
        return 90.0;
    }
    const double cosAngle = std::abs(step[dominantAxis(step)]) / len;
    return std::acos(glm::clamp(cosAngle, 0.0, 1.0)) * 180.0 / M_PI;
}

proto::Result<AxisMapping> mapAxes(const std::array<glm::dvec3, 3>& stepLpsMm, const std::string& file) {
    AxisMapping m;
    std::array<int, 3> usedBy{-1, -1, -1};
    for (int a = 0; a < 3; ++a) {
        const glm::dvec3& s = stepLpsMm[a];
        const double len = glm::length(s);
        if (!std::isfinite(len) || !(len > 0)) {
            return proto::makeError(
                proto::ErrorCode::CorruptData,
                file + ": voxel axis " + AXIS_FILE_NAMES[a] + " has no length or direction");
        }
        const double deg = deviationFromAxisDeg(s);
        if (deg > MAX_AXIS_DEVIATION_DEG) {
            return proto::makeError(proto::ErrorCode::Unsupported,
                                    file + ": oblique volume: voxel axis " + AXIS_FILE_NAMES[a] + " is " +
                                        formatDeg(deg) + " deg from the nearest patient axis (at most " +
                                        formatDeg(MAX_AXIS_DEVIATION_DEG) +
                                        " deg is accepted, no resampling)");
        }
        const int p = dominantAxis(s);
        if (usedBy[p] >= 0) {
            return proto::makeError(proto::ErrorCode::CorruptData,
                                    file + ": voxel axes " + AXIS_FILE_NAMES[usedBy[p]] + " and " +
                                        AXIS_FILE_NAMES[a] + " both run " + AXIS_PATIENT_NAMES[p]);
        }
        usedBy[p] = a;
        m.patientAxis[a] = p;
        m.reversed[a] = s[p] < 0;
    }
    return m;
}

proto::Result<Volume> toCanonical(FileGrid&& grid, const std::string& file) {
    const std::size_t count = static_cast<std::size_t>(grid.dims.x) * grid.dims.y * grid.dims.z;
    if (grid.dims.x <= 0 || grid.dims.y <= 0 || grid.dims.z <= 0 || grid.hu.size() != count) {
        return proto::makeError(proto::ErrorCode::Internal,
                                file + ": grid size does not match its dimensions");
    }
    auto mapping = mapAxes(grid.stepLpsMm, file);
    if (!mapping) {
        return mapping.error();
    }
    const AxisMapping& m = *mapping;

    Volume v;
    v.originLpsMm = grid.originLpsMm;
    for (int a = 0; a < 3; ++a) {
        const int p = m.patientAxis[a];
        v.dims[p] = grid.dims[a];
        v.spacingMm[p] = glm::length(grid.stepLpsMm[a]);
        if (m.reversed[a]) {
            // The canonical first voxel is the file's last along this axis.
            v.originLpsMm += static_cast<double>(grid.dims[a] - 1) * grid.stepLpsMm[a];
        }
    }

    const bool identity = m.patientAxis == std::array<int, 3>{0, 1, 2} &&
                          m.reversed == std::array<bool, 3>{false, false, false};
    if (identity) {
        v.hu = std::move(grid.hu);
        return v;
    }

    // Walk the file in its own order; each file axis moves the canonical offset by a signed stride.
    const std::array<std::ptrdiff_t, 3> canonicalStride{1, v.dims.x,
                                                        static_cast<std::ptrdiff_t>(v.dims.x) * v.dims.y};
    std::array<std::ptrdiff_t, 3> stride{};
    std::ptrdiff_t start = 0;
    for (int a = 0; a < 3; ++a) {
        const std::ptrdiff_t s = canonicalStride[m.patientAxis[a]];
        stride[a] = m.reversed[a] ? -s : s;
        if (m.reversed[a]) {
            start += (grid.dims[a] - 1) * s;
        }
    }
    v.hu.resize(count);
    const int16_t* src = grid.hu.data();
    for (int z = 0; z < grid.dims.z; ++z) {
        for (int y = 0; y < grid.dims.y; ++y) {
            std::ptrdiff_t o = start + z * stride[2] + y * stride[1];
            for (int x = 0; x < grid.dims.x; ++x, o += stride[0]) {
                v.hu[static_cast<std::size_t>(o)] = *src++;
            }
        }
    }
    return v;
}

}  // namespace slabcast::volume
