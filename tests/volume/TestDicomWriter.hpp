#pragma once
// Writes small DICOM slice files for the loader tests with GDCM's plain Writer and a hand-built data
// set, so each test controls exactly what is in the file: geometry, rescale, signed or unsigned and
// BitsStored, a missing pixel data element. Patient fields hold recognisable fake identifiers so the
// tests can check that none of them ever reaches a message or a volume name.

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <gdcmDataElement.h>
#include <gdcmDataSet.h>
#include <gdcmTag.h>
#include <gdcmTransferSyntax.h>
#include <gdcmVR.h>
#include <gdcmWriter.h>
#include <glm/glm.hpp>

#include "VolumeTestSupport.hpp"

namespace slabcast::volume::test {

inline constexpr const char* FAKE_PATIENT_NAME = "SECRETNAME^PATIENT";
inline constexpr const char* FAKE_PATIENT_ID = "PIDSECRET42";
inline constexpr const char* FAKE_BIRTH_DATE = "19350517";

struct DicomSliceSpec {
    int rows = 4;
    int columns = 5;
    glm::dvec3 positionLpsMm{0.0};
    glm::dvec3 rowDir{1, 0, 0};
    glm::dvec3 colDir{0, 1, 0};
    glm::dvec2 pixelSpacingMm{1.0, 1.0};  // (between rows, between columns), as DICOM orders it
    std::vector<int32_t> stored;          // rows * columns raw stored values, row by row
    bool isSigned = true;
    int bitsAllocated = 16;
    int bitsStored = 16;
    double slope = 1.0;
    double intercept = 0.0;
    std::string seriesUid = "1.2.826.0.1.3680043.9.7777.1";
    std::string seriesNumber = "3";
    std::string modality = "CT";
    int instanceNumber = 1;
    bool writePixelData = true;
};

inline std::string decimal(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

inline void putString(gdcm::DataSet& ds, uint16_t g, uint16_t e, gdcm::VR vr, std::string v) {
    if (v.size() % 2 != 0) {
        v += vr == gdcm::VR::UI ? '\0' : ' ';
    }
    gdcm::DataElement de(gdcm::Tag(g, e));
    de.SetVR(vr);
    de.SetByteValue(v.data(), static_cast<uint32_t>(v.size()));
    ds.Replace(de);
}

inline void putUs(gdcm::DataSet& ds, uint16_t g, uint16_t e, uint16_t v) {
    gdcm::DataElement de(gdcm::Tag(g, e));
    de.SetVR(gdcm::VR::US);
    de.SetByteValue(reinterpret_cast<const char*>(&v), 2);
    ds.Replace(de);
}

inline void writeDicomSlice(const std::string& path, const DicomSliceSpec& s) {
    gdcm::Writer writer;
    writer.SetFileName(path.c_str());
    writer.GetFile().GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
    gdcm::DataSet& ds = writer.GetFile().GetDataSet();
    const std::string instanceUid = s.seriesUid + "." + std::to_string(s.instanceNumber) + ".9";
    putString(ds, 0x0008, 0x0016, gdcm::VR::UI, "1.2.840.10008.5.1.4.1.1.2");  // CT Image Storage
    putString(ds, 0x0008, 0x0018, gdcm::VR::UI, instanceUid);
    putString(ds, 0x0008, 0x0060, gdcm::VR::CS, s.modality);
    putString(ds, 0x0010, 0x0010, gdcm::VR::PN, FAKE_PATIENT_NAME);
    putString(ds, 0x0010, 0x0020, gdcm::VR::LO, FAKE_PATIENT_ID);
    putString(ds, 0x0010, 0x0030, gdcm::VR::DA, FAKE_BIRTH_DATE);
    putString(ds, 0x0020, 0x000d, gdcm::VR::UI, "1.2.826.0.1.3680043.9.7777");
    putString(ds, 0x0020, 0x000e, gdcm::VR::UI, s.seriesUid);
    putString(ds, 0x0020, 0x0011, gdcm::VR::IS, s.seriesNumber);
    putString(ds, 0x0020, 0x0013, gdcm::VR::IS, std::to_string(s.instanceNumber));
    const glm::dvec3 p = s.positionLpsMm;
    putString(ds, 0x0020, 0x0032, gdcm::VR::DS, decimal(p.x) + "\\" + decimal(p.y) + "\\" + decimal(p.z));
    putString(ds, 0x0020, 0x0037, gdcm::VR::DS,
              decimal(s.rowDir.x) + "\\" + decimal(s.rowDir.y) + "\\" + decimal(s.rowDir.z) + "\\" +
                  decimal(s.colDir.x) + "\\" + decimal(s.colDir.y) + "\\" + decimal(s.colDir.z));
    putString(ds, 0x0018, 0x0050, gdcm::VR::DS, "99");  // a SliceThickness the loader must not use
    putUs(ds, 0x0028, 0x0002, 1);
    putString(ds, 0x0028, 0x0004, gdcm::VR::CS, "MONOCHROME2");
    putUs(ds, 0x0028, 0x0010, static_cast<uint16_t>(s.rows));
    putUs(ds, 0x0028, 0x0011, static_cast<uint16_t>(s.columns));
    putString(ds, 0x0028, 0x0030, gdcm::VR::DS,
              decimal(s.pixelSpacingMm.x) + "\\" + decimal(s.pixelSpacingMm.y));
    putUs(ds, 0x0028, 0x0100, static_cast<uint16_t>(s.bitsAllocated));
    putUs(ds, 0x0028, 0x0101, static_cast<uint16_t>(s.bitsStored));
    putUs(ds, 0x0028, 0x0102, static_cast<uint16_t>(s.bitsStored - 1));
    putUs(ds, 0x0028, 0x0103, s.isSigned ? 1 : 0);
    putString(ds, 0x0028, 0x1052, gdcm::VR::DS, decimal(s.intercept));
    putString(ds, 0x0028, 0x1053, gdcm::VR::DS, decimal(s.slope));
    if (s.writePixelData) {
        std::vector<char> bytes(s.stored.size() * static_cast<std::size_t>(s.bitsAllocated / 8));
        for (std::size_t n = 0; n < s.stored.size(); ++n) {
            if (s.bitsAllocated == 8) {
                bytes[n] = static_cast<char>(s.stored[n]);
            } else {
                const auto v = static_cast<uint16_t>(s.stored[n]);
                std::memcpy(&bytes[2 * n], &v, 2);
            }
        }
        gdcm::DataElement de(gdcm::Tag(0x7fe0, 0x0010));
        de.SetVR(s.bitsAllocated == 8 ? gdcm::VR::OB : gdcm::VR::OW);
        de.SetByteValue(bytes.data(), static_cast<uint32_t>(bytes.size()));
        ds.Replace(de);
    }
    if (!writer.Write()) {
        throw std::runtime_error("gdcm::Writer failed for " + path);
    }
}

// One DICOM file per slice along the grid's file axis 2; returns the files in slice order. The
// slice geometry follows DICOM: columns step along the row direction, rows along the column one.
// names[k] (when given) names slice k's file, instance numbers come from instanceNumbers[k].
inline std::vector<std::string> writeDicomSeries(const std::filesystem::path& dir, const FileGrid& g,
                                                 DicomSliceSpec base = {},
                                                 std::vector<std::string> names = {},
                                                 std::vector<int> instanceNumbers = {}) {
    std::vector<std::string> files;
    const std::size_t perSlice = static_cast<std::size_t>(g.dims.x) * g.dims.y;
    for (int k = 0; k < g.dims.z; ++k) {
        DicomSliceSpec s = base;
        s.columns = g.dims.x;
        s.rows = g.dims.y;
        s.rowDir = glm::normalize(g.stepLpsMm[0]);
        s.colDir = glm::normalize(g.stepLpsMm[1]);
        s.pixelSpacingMm = {glm::length(g.stepLpsMm[1]), glm::length(g.stepLpsMm[0])};
        s.positionLpsMm = g.originLpsMm + static_cast<double>(k) * g.stepLpsMm[2];
        s.instanceNumber = instanceNumbers.empty() ? k + 1 : instanceNumbers[static_cast<std::size_t>(k)];
        s.stored.resize(perSlice);
        for (std::size_t n = 0; n < perSlice; ++n) {
            const double hu = g.hu[k * perSlice + n];
            s.stored[n] = static_cast<int32_t>(std::lround((hu - s.intercept) / s.slope));
        }
        const std::string name =
            names.empty() ? "slice" + std::to_string(k) + ".dcm" : names[static_cast<std::size_t>(k)];
        files.push_back((dir / name).string());
        writeDicomSlice(files.back(), s);
    }
    return files;
}

}  // namespace slabcast::volume::test
