#pragma once
// The chest phantom's anatomy, defined in millimetres so that every grid samples the same patient:
// volume space as in proto::VolumeShape::voxelCenterMm (origin at the volume's centre, x to the
// patient's left, y to posterior, z to superior). The default 358 x 358 x 250 mm box holds the whole
// chest from the lung apices to the costophrenic recesses; a smaller box crops it, a larger one adds
// air. Nothing here depends on the noise seed: the seed changes the noise, never the anatomy.
//
// The anatomy is a background function (air, skin, fat, muscle, lungs, mediastinal fat, diaphragm,
// liver, stomach) painted over by an ordered list of shapes (heart, great vessels, pulmonary vessel
// trees, airways, nodules, spine, ribs, sternum, clavicles, scapulae). Building it takes tens of ms.
// Immutable after construction, so any thread may read it.

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "volume/PhantomShape.hpp"

namespace slabcast::volume {

// The tissue values, before noise.
inline constexpr int16_t PHANTOM_AIR_HU = -1000;
inline constexpr int16_t PHANTOM_LUNG_HU = -850;  // at mid-depth; +-15 HU from anterior to posterior
inline constexpr int16_t PHANTOM_FAT_HU = -100;
inline constexpr int16_t PHANTOM_SKIN_HU = 40;
inline constexpr int16_t PHANTOM_MUSCLE_HU = 45;
inline constexpr int16_t PHANTOM_BLOOD_HU = 40;  // heart, great vessels, pulmonary vessels
inline constexpr int16_t PHANTOM_LIVER_HU = 55;
inline constexpr int16_t PHANTOM_STOMACH_HU = 25;
inline constexpr int16_t PHANTOM_CORTEX_HU = 1000;  // cortical bone: vertebral bodies, ribs, sternum
inline constexpr int16_t PHANTOM_MARROW_HU = 450;   // the cancellous core, darker than its cortex
inline constexpr int16_t PHANTOM_CARTILAGE_HU = 120;
// The noise is clipped to the 12-bit CT range [PHANTOM_MIN_HU, PHANTOM_MAX_HU].
inline constexpr int16_t PHANTOM_MIN_HU = -1024;
inline constexpr int16_t PHANTOM_MAX_HU = 3071;

// A solid nodule: a sphere painted over lung and vessels.
struct PhantomNodule {
    glm::dvec3 centreMm{0};
    double diameterMm = 0;
    int16_t hu = 0;
};

// A point well inside one tissue, with its noise-free value and how far the value may vary there
// (the lungs' gravity gradient); for tests and demos.
struct PhantomLandmark {
    std::string name;
    glm::dvec3 pointMm{0};
    int16_t hu = 0;
    int16_t toleranceHu = 0;
};

// Nine nodules from 3 to 20 mm in both lungs at different heights.
const std::vector<PhantomNodule>& phantomNodules();
// Air, fat, both lungs, heart, liver, vertebral body, sternum, trachea.
const std::vector<PhantomLandmark>& phantomLandmarks();

class PhantomAnatomy {
  public:
    PhantomAnatomy();

    // The background's HU at a point: the per-voxel hot path, so it is cheap and branchy, not a list.
    int16_t backgroundHu(double xMm, double yMm, double zMm) const;
    // The same for a row of count voxels at xsMm[0..count) (bit-identical to backgroundHu, faster).
    void backgroundRow(double yMm, double zMm, const double* xsMm, int count, int16_t* out) const;
    // Whether a point is lung parenchyma before any shape is painted (vessels grow only there).
    bool isLung(glm::dvec3 pMm) const;
    // Painted over the background in this order; the last shape containing a point decides its value.
    const std::vector<PhantomShape>& shapes() const { return mShapes; }

    std::size_t vesselSegmentCount() const { return mVesselSegments; }
    std::size_t airwaySegmentCount() const { return mAirwaySegments; }

  private:
    std::vector<PhantomShape> mShapes;
    std::vector<PhantomShape> mMediastinum;  // organs the pulmonary trees must keep out of
    std::size_t mVesselSegments = 0;
    std::size_t mAirwaySegments = 0;
};

}  // namespace slabcast::volume
