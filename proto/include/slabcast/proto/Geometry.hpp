#pragma once
// The projection geometry: the product's definition (proto/GEOMETRY.md). Every renderer, the float64
// reference and the GL shader alike, evaluates exactly what these pure functions describe, so the
// geometry lives here once. All values are float64, in mm and volume space unless a name says else.
//
// Volume space: voxel (i, j, k) of an nx x ny x nz grid with spacing (sx, sy, sz) has its centre at
// ((i + 0.5 - nx/2) sx, (j + 0.5 - ny/2) sy, (k + 0.5 - nz/2) sz); i runs to the patient's left,
// j to posterior, k to superior (LPS).

#include <array>
#include <optional>

#include <glm/glm.hpp>

#include "slabcast/proto/Result.hpp"
#include "slabcast/proto/View.hpp"

namespace slabcast::proto {

enum class Eye { Left = 0, Right = 1 };

struct VolumeShape {
    glm::ivec3 dims{1, 1, 1};
    glm::dvec3 spacingMm{1, 1, 1};

    glm::dvec3 extentMm() const { return glm::dvec3(dims) * spacingMm; }
    // Centre of voxel (i, j, k) in volume space.
    glm::dvec3 voxelCenterMm(glm::dvec3 index) const {
        return (index + 0.5 - glm::dvec3(dims) * 0.5) * spacingMm;
    }
    // Continuous voxel index of a point (inverse of voxelCenterMm).
    glm::dvec3 continuousIndex(glm::dvec3 pMm) const {
        return pMm / spacingMm + glm::dvec3(dims) * 0.5 - 0.5;
    }
    // Inside the volume's box (closed): a sample exists there.
    bool contains(glm::dvec3 pMm) const;
};

// The slab's N planes: plane n (0 nearest the viewer) at volume z = firstZMm + n * stepMm.
struct SlabPlanes {
    int count = 1;           // N = max(1, round(t s / sz))
    double thicknessMm = 0;  // t, resolved (a null thickness is one slice)
    double firstZMm = 0;     // c - t/2 + 0.5 t/N
    double stepMm = 0;       // t / N
    // The planes that can meet the volume's box at all: [firstInside, lastInside]. Rotation turns the
    // planes with the volume, so in volume space every plane is axial and those outside the box's z
    // range give no sample for any ray. Empty when firstInside > lastInside.
    int firstInside = 0;
    int lastInside = -1;
    double falloffPerPlane = 0;  // b t / N: w_n = exp(-falloffPerPlane (n + 0.5))

    double planeZMm(int n) const { return firstZMm + n * stepMm; }
    double weight(int n) const;
    bool empty() const { return firstInside > lastInside; }
};

// One eye's rays in volume space: pixel (u, v) looks from eyeMm through
// pixelOriginMm + (u + 0.5) pixelStepUMm + (v + 0.5) pixelStepVMm.
struct EyeRays {
    glm::dvec3 eyeMm{0};
    glm::dvec3 pixelOriginMm{0};
    glm::dvec3 pixelStepUMm{0};
    glm::dvec3 pixelStepVMm{0};

    glm::dvec3 screenPointMm(double u, double v) const {
        return pixelOriginMm + (u + 0.5) * pixelStepUMm + (v + 0.5) * pixelStepVMm;
    }
};

struct StereoGeometry {
    VolumeShape volume;
    SlabPlanes planes;
    std::array<EyeRays, 2> eyes;  // indexed by Eye
    bool monoscopic = false;      // parallax 0: both eyes identical, render one
    glm::dmat3 rotation{1.0};     // Ry(y) Rx(x): volume offsets to world
    double slabCenterMm = 0;

    const EyeRays& eye(Eye e) const { return eyes[static_cast<int>(e)]; }
};

// Reduces an angle in degrees to [-180, 180) exactly enough that 1e6 or -720 degrees lose nothing
// that matters (fmod is exact in binary floating point).
double reduceDegrees(double deg);

// Ry(yDeg) Rx(xDeg), right-handed.
glm::dmat3 rotationMatrix(double xDeg, double yDeg);

// The slab's planes for a view of a volume (N, positions, weights, the planes inside the box).
SlabPlanes slabPlanes(const View& view, const VolumeShape& volume);

// Everything a renderer needs; refuses views whose image or plane count exceeds the given limits.
Result<StereoGeometry> stereoGeometry(const View& view, const VolumeShape& volume);

// Where a ray from eye through screenPoint crosses the plane z = zMm, in volume space; empty when the
// crossing is behind the eye (t <= 0) or the ray runs parallel to the planes.
std::optional<glm::dvec3> crossPlane(const glm::dvec3& eyeMm, const glm::dvec3& screenPointMm, double zMm);

// g(v) = clamp((v - L) / W + 0.5, 0, 1); NaN never comes out (a NaN input maps to 0).
double displayValue(double hu, double level, double width);

// round(255 x) or round(65535 x) for x in [0, 1].
int quantize(double x, int bits);

// The largest number of planes a view may ask for; views beyond it are refused.
inline constexpr int MAX_SLAB_PLANES = 16384;

}  // namespace slabcast::proto
