#pragma once
// One DICOM slice file as the series loader needs it: the geometry and pixel-format attributes read
// from its header (GDCM, stopping before the pixel data), and a reader for its pixels in HU. Only
// these attributes are read out of the file; nothing patient-identifying is kept.

#include <cstdint>
#include <filesystem>
#include <string>

#include <glm/glm.hpp>

#include "slabcast/proto/Result.hpp"
#include "volume/HuClamp.hpp"

namespace slabcast::volume {

struct DicomSlice {
    std::filesystem::path file;
    std::string seriesUid;           // (0020,000E); empty when absent
    std::string seriesNumber;        // (0020,0011)
    std::string modality;            // (0008,0060)
    glm::dvec3 positionLpsMm{0.0};   // ImagePositionPatient: centre of the first transmitted pixel
    glm::dvec3 rowDir{1, 0, 0};      // ImageOrientationPatient[0..2]: direction of increasing column
    glm::dvec3 colDir{0, 1, 0};      // ImageOrientationPatient[3..5]: direction of increasing row
    glm::dvec2 pixelSpacingMm{1.0};  // PixelSpacing: (between rows, between columns)
    bool hasPixelSpacing = false;
    double sliceThicknessMm = 0;  // only for a single slice; series use the positions
    int rows = 0;
    int columns = 0;
    double slope = 1.0;
    double intercept = 0.0;

    glm::dvec3 normal() const { return glm::cross(rowDir, colDir); }
};

// The slice's header, or an error saying why not: ErrorCode::Unsupported for a file that is not an
// image slice at all (not DICOM, a DICOMDIR, no position, colour, multi-frame: the series loader
// skips those with a warning), CorruptData for a DICOM file that is cut short or malformed (an error:
// skipping it could silently drop a slice). Never throws.
proto::Result<DicomSlice> readDicomSliceHeader(const std::filesystem::path& file);

// Decodes the slice's pixels into rows * columns HU values (row by row), applying its rescale and
// its BitsStored/HighBit/PixelRepresentation. Errors name the file. Never throws.
proto::Result<void> readDicomSlicePixels(const DicomSlice& slice, HuClamp& clamp, int16_t* out);

}  // namespace slabcast::volume
