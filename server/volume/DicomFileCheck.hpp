#pragma once
// A structural check of a DICOM file that slabcast makes itself before GDCM sees it. Debian's GDCM is
// built with assertions on, and a file cut short in its header (an interrupted copy) or some
// malformed DICOMDIRs abort the whole process inside GDCM instead of failing; a file cut short inside
// its pixel data is read "successfully", zero-filled, with only a log line. So every element header
// is walked (values are skipped, not read) and each length is checked against the file's size.

#include <filesystem>
#include <string>

namespace slabcast::volume {

struct DicomFileVerdict {
    enum class Kind {
        Ok,        // structurally sound: GDCM may read it
        NotDicom,  // not a DICOM file, or a DICOM file that is never an image (a DICOMDIR): skip it
        Broken,    // a DICOM file that is cut short or malformed: an error, never silently skipped
    };
    Kind kind = Kind::Ok;
    std::string problem;  // empty when Ok; otherwise what is wrong, without the file's name
};

DicomFileVerdict checkDicomFile(const std::filesystem::path& file);

}  // namespace slabcast::volume
