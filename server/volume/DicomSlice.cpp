#include "volume/DicomSlice.hpp"

#include <charconv>
#include <cstring>
#include <exception>
#include <set>
#include <vector>

#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmReader.h>
#include <gdcmStringFilter.h>
#include <gdcmTag.h>

#include "volume/DicomFileCheck.hpp"

namespace slabcast::volume {

namespace {

using proto::ErrorCode;
using proto::makeError;

const gdcm::Tag PIXEL_DATA(0x7fe0, 0x0010);

// DICOM decimal strings: backslash-separated, space padded. from_chars ignores the locale.
std::vector<double> parseNumbers(const std::string& text) {
    std::vector<double> values;
    const char* p = text.data();
    const char* end = p + text.size();
    while (p < end) {
        while (p < end && (*p == ' ' || *p == '\\' || *p == '\0' || *p == '+')) {
            ++p;
        }
        if (p == end) {
            break;
        }
        double v = 0;
        const auto [next, ec] = std::from_chars(p, end, v);
        if (ec != std::errc()) {
            return {};  // one bad value makes the whole attribute unusable
        }
        values.push_back(v);
        p = next;
    }
    return values;
}

std::string trimmed(std::string s) {
    while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) {
        s.pop_back();
    }
    return s;
}

std::string fileName(const std::filesystem::path& file) {
    return file.string();
}

// The stored bits of one sample, shifted down, masked and sign-extended as the pixel format says.
template <class Raw>
inline double storedValue(Raw raw, unsigned shift, uint64_t mask, bool isSigned, uint64_t signBit) {
    uint64_t v = (static_cast<uint64_t>(raw) >> shift) & mask;
    if (isSigned && (v & signBit)) {
        return static_cast<double>(static_cast<int64_t>(v) - static_cast<int64_t>(signBit << 1));
    }
    return static_cast<double>(v);
}

template <class Raw>
void convertPixels(const char* buffer, std::size_t n, const gdcm::PixelFormat& pf, double slope,
                   double intercept, HuClamp& clamp, int16_t* out) {
    const unsigned bitsStored = pf.GetBitsStored();
    const unsigned shift = pf.GetHighBit() + 1u >= bitsStored ? pf.GetHighBit() + 1u - bitsStored : 0u;
    const uint64_t mask = bitsStored >= 64 ? ~uint64_t{0} : (uint64_t{1} << bitsStored) - 1;
    const uint64_t signBit = uint64_t{1} << (bitsStored - 1);
    const bool isSigned = pf.GetPixelRepresentation() == 1;
    for (std::size_t i = 0; i < n; ++i) {
        Raw raw;  // memcpy: the buffer is chars, reading it through a Raw* would break aliasing rules
        std::memcpy(&raw, buffer + i * sizeof(Raw), sizeof(Raw));
        out[i] = clamp(storedValue(raw, shift, mask, isSigned, signBit) * slope + intercept);
    }
}

}  // namespace

proto::Result<DicomSlice> readDicomSliceHeader(const std::filesystem::path& file) {
    if (const DicomFileVerdict v = checkDicomFile(file); v.kind != DicomFileVerdict::Kind::Ok) {
        return makeError(
            v.kind == DicomFileVerdict::Kind::NotDicom ? ErrorCode::Unsupported : ErrorCode::CorruptData,
            fileName(file) + ": " + v.problem);
    }
    try {
        gdcm::Reader reader;
        reader.SetFileName(file.c_str());
        if (!reader.ReadUpToTag(PIXEL_DATA, std::set<gdcm::Tag>{})) {
            return makeError(ErrorCode::CorruptData, fileName(file) + ": not a DICOM file GDCM can parse");
        }
        gdcm::StringFilter sf;
        sf.SetFile(reader.GetFile());
        const auto text = [&](uint16_t group, uint16_t element) {
            return trimmed(sf.ToString(gdcm::Tag(group, element)));
        };
        const auto numbers = [&](uint16_t group, uint16_t element) {
            return parseNumbers(sf.ToString(gdcm::Tag(group, element)));
        };

        DicomSlice s;
        s.file = file;
        s.seriesUid = text(0x0020, 0x000e);
        s.seriesNumber = text(0x0020, 0x0011);
        s.modality = text(0x0008, 0x0060);

        const auto rows = numbers(0x0028, 0x0010);
        const auto columns = numbers(0x0028, 0x0011);
        if (rows.size() != 1 || columns.size() != 1 || rows[0] < 1 || columns[0] < 1) {
            return makeError(ErrorCode::Unsupported, fileName(file) + ": not an image (no Rows/Columns)");
        }
        s.rows = static_cast<int>(rows[0]);
        s.columns = static_cast<int>(columns[0]);
        const auto samples = numbers(0x0028, 0x0002);
        if (!samples.empty() && samples[0] != 1) {
            return makeError(ErrorCode::Unsupported, fileName(file) +
                                                         ": not a greyscale image (SamplesPerPixel " +
                                                         std::to_string(static_cast<int>(samples[0])) + ")");
        }
        // GDCM's ImageReader asserts (aborts) on a FrameIncrementPointer without NumberOfFrames, as in
        // pydicom's rtdose_1frame.dcm.
        const auto frames = numbers(0x0028, 0x0008);
        if (frames.empty() && reader.GetFile().GetDataSet().FindDataElement(gdcm::Tag(0x0028, 0x0009))) {
            return makeError(
                ErrorCode::CorruptData,
                fileName(file) +
                    ": malformed multi-frame header (FrameIncrementPointer without NumberOfFrames)");
        }
        if (!frames.empty() && frames[0] > 1) {
            return makeError(ErrorCode::Unsupported, fileName(file) + ": multi-frame images (" +
                                                         std::to_string(static_cast<int>(frames[0])) +
                                                         " frames) are not supported");
        }
        const auto position = numbers(0x0020, 0x0032);
        const auto orientation = numbers(0x0020, 0x0037);
        if (position.size() != 3 || orientation.size() != 6) {
            return makeError(
                ErrorCode::Unsupported,
                fileName(file) +
                    ": not a slice of a volume (no ImagePositionPatient/ImageOrientationPatient)");
        }
        s.positionLpsMm = {position[0], position[1], position[2]};
        s.rowDir = {orientation[0], orientation[1], orientation[2]};
        s.colDir = {orientation[3], orientation[4], orientation[5]};
        const double rowLen = glm::length(s.rowDir);
        const double colLen = glm::length(s.colDir);
        if (!(rowLen > 0.5) || !(colLen > 0.5) ||
            std::abs(glm::dot(s.rowDir, s.colDir)) > 0.01 * rowLen * colLen) {
            return makeError(
                ErrorCode::CorruptData,
                fileName(file) + ": ImageOrientationPatient is not two perpendicular directions");
        }
        s.rowDir /= rowLen;
        s.colDir /= colLen;
        if (const auto spacing = numbers(0x0028, 0x0030);
            spacing.size() == 2 && spacing[0] > 0 && spacing[1] > 0) {
            s.pixelSpacingMm = {spacing[0], spacing[1]};
            s.hasPixelSpacing = true;
        }
        if (const auto thickness = numbers(0x0018, 0x0088); thickness.size() == 1 && thickness[0] > 0) {
            s.sliceThicknessMm = thickness[0];  // SpacingBetweenSlices
        } else if (const auto t = numbers(0x0018, 0x0050); t.size() == 1 && t[0] > 0) {
            s.sliceThicknessMm = t[0];
        }
        if (const auto slope = numbers(0x0028, 0x1053); slope.size() == 1 && slope[0] != 0) {
            s.slope = slope[0];
        }
        if (const auto intercept = numbers(0x0028, 0x1052); intercept.size() == 1) {
            s.intercept = intercept[0];
        }
        return s;
    } catch (const std::exception& e) {
        return makeError(ErrorCode::CorruptData,
                         fileName(file) + ": GDCM failed reading the header: " + e.what());
    }
}

proto::Result<void> readDicomSlicePixels(const DicomSlice& slice, HuClamp& clamp, int16_t* out) {
    const std::string name = fileName(slice.file);
    try {
        gdcm::ImageReader reader;
        reader.SetFileName(slice.file.c_str());
        if (!reader.Read()) {
            return makeError(
                ErrorCode::CorruptData,
                name + ": pixel data missing, truncated or undecodable (gdcm::ImageReader failed)");
        }
        const gdcm::Image& image = reader.GetImage();
        if (static_cast<int>(image.GetColumns()) != slice.columns ||
            static_cast<int>(image.GetRows()) != slice.rows) {
            return makeError(ErrorCode::CorruptData,
                             name + ": the pixel data's size differs from Rows/Columns");
        }
        const gdcm::PixelFormat& pf = image.GetPixelFormat();
        const unsigned bitsAllocated = pf.GetBitsAllocated();
        if (pf.GetSamplesPerPixel() != 1 ||
            (bitsAllocated != 8 && bitsAllocated != 16 && bitsAllocated != 32) || pf.GetBitsStored() < 1 ||
            pf.GetBitsStored() > bitsAllocated) {
            return makeError(ErrorCode::Unsupported,
                             name + ": pixel format " + pf.GetScalarTypeAsString() + " with " +
                                 std::to_string(bitsAllocated) + " bits allocated, " +
                                 std::to_string(pf.GetBitsStored()) + " stored is not supported");
        }
        const std::size_t n = static_cast<std::size_t>(slice.rows) * slice.columns;
        const std::size_t expected = n * (bitsAllocated / 8);
        // checkDicomFile (in readDicomSliceHeader) caught files cut short; this catches an element
        // that is complete but declares too few bytes for Rows x Columns.
        const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
        if (!ds.FindDataElement(PIXEL_DATA)) {
            return makeError(ErrorCode::CorruptData, name + ": no pixel data");
        }
        const gdcm::DataElement& pixelData = ds.GetDataElement(PIXEL_DATA);
        if (const gdcm::ByteValue* bv = pixelData.GetByteValue();
            bv != nullptr && bv->GetLength() < expected) {
            return makeError(ErrorCode::CorruptData, name + ": pixel data truncated (" +
                                                         std::to_string(bv->GetLength()) + " bytes, " +
                                                         std::to_string(expected) + " expected)");
        }
        if (image.GetBufferLength() < expected) {
            return makeError(ErrorCode::CorruptData,
                             name + ": pixel data truncated (" + std::to_string(image.GetBufferLength()) +
                                 " bytes decoded, " + std::to_string(expected) + " expected)");
        }
        std::vector<char> buffer(image.GetBufferLength());
        if (!image.GetBuffer(buffer.data())) {
            return makeError(ErrorCode::CorruptData,
                             name + ": pixel data could not be decoded (gdcm::Image::GetBuffer failed)");
        }
        switch (bitsAllocated) {
            case 8:
                convertPixels<uint8_t>(buffer.data(), n, pf, slice.slope, slice.intercept, clamp, out);
                break;
            case 16:
                convertPixels<uint16_t>(buffer.data(), n, pf, slice.slope, slice.intercept, clamp, out);
                break;
            default:
                convertPixels<uint32_t>(buffer.data(), n, pf, slice.slope, slice.intercept, clamp, out);
                break;
        }
        return {};
    } catch (const std::exception& e) {
        return makeError(ErrorCode::CorruptData, name + ": GDCM failed reading the pixels: " + e.what());
    }
}

}  // namespace slabcast::volume
