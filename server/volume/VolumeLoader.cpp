#include "volume/VolumeLoader.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <system_error>

#include "volume/ChestPhantom.hpp"
#include "volume/DicomReaderProcess.hpp"
#include "volume/NiftiLoader.hpp"
#include "volume/NrrdLoader.hpp"
#include "volume/PhantomSpec.hpp"

namespace slabcast::volume {

namespace {

namespace fs = std::filesystem;
using proto::ErrorCode;
using proto::makeError;

bool endsWith(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string lowered(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

// A file slabcast takes for DICOM even without a .dcm name: "DICM" at byte 128 (the Part 10 preamble).
bool hasDicomPreamble(const fs::path& file) {
    std::FILE* f = std::fopen(file.c_str(), "rb");
    if (f == nullptr) {
        return false;
    }
    char magic[4] = {};
    const bool ok = std::fseek(f, 128, SEEK_SET) == 0 && std::fread(magic, 1, 4, f) == 4;
    std::fclose(f);
    return ok && magic[0] == 'D' && magic[1] == 'I' && magic[2] == 'C' && magic[3] == 'M';
}

proto::Result<std::shared_ptr<const Volume>> dispatch(const std::string& source, const LoadOptions& options) {
    if (isPhantomSource(source)) {
        auto spec = parsePhantomSpec(source);
        if (!spec) {
            return spec.error();
        }
        return std::shared_ptr<const Volume>(std::make_shared<Volume>(makeChestPhantom(*spec)));
    }
    std::error_code ec;
    const fs::file_status status = fs::status(source, ec);
    if (ec || !fs::exists(status)) {
        return makeError(ErrorCode::NotFound, source + ": no such file or folder");
    }
    if (fs::is_directory(status)) {
        return loadDicomSeries(source, options);
    }
    const std::string name = lowered(fs::path(source).filename().string());
    if (endsWith(name, ".nii") || endsWith(name, ".nii.gz")) {
        return loadNifti(source, options);
    }
    if (endsWith(name, ".nrrd") || endsWith(name, ".nhdr")) {
        return loadNrrd(source, options);
    }
    if (endsWith(name, ".dcm") || endsWith(name, ".dicom") || hasDicomPreamble(source)) {
        return loadDicomSeries(source, options);
    }
    return makeError(ErrorCode::Unsupported,
                     source +
                         ": not a volume slabcast can read (expected a DICOM series folder, a DICOM file, "
                         ".nii, .nii.gz, .nrrd, .nhdr or phantom[:NXxNYxNZ[:SEED]])");
}

}  // namespace

proto::Result<std::shared_ptr<const Volume>> loadVolume(const std::string& source,
                                                        const LoadOptions& options) {
    // Loaders return errors; this is the last line against a library that throws instead.
    try {
        return dispatch(source, options);
    } catch (const std::bad_alloc&) {
        return makeError(ErrorCode::TooLarge, source + ": out of memory while loading");
    } catch (const std::exception& e) {
        return makeError(ErrorCode::Internal, source + ": unexpected failure while loading: " + e.what());
    }
}

}  // namespace slabcast::volume
