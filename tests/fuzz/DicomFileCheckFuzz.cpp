// The DICOM structural check (volume/DicomFileCheck), the part of the DICOM path that runs in the
// server itself: it decides which files are handed to GDCM in the child process, so it must never
// crash, hang or read past the file on any content.
#include <cstddef>
#include <cstdint>

#include "FuzzFile.hpp"
#include "volume/DicomFileCheck.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    (void)slabcast::volume::checkDicomFile(slabcast::fuzz::writeFuzzFile(data, size, ".dcm"));
    return 0;
}
