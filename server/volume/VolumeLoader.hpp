#pragma once
// Loads any volume slabcast understands into the canonical grid (Volume.hpp): a DICOM series folder,
// NIfTI-1 (.nii, .nii.gz), NRRD (.nrrd, .nhdr), or the built-in phantom ("phantom", or
// "phantom:NXxNYxNZ" / "phantom:NXxNYxNZ:SEED" for other sizes). Errors name the file and the problem;
// warnings (a documented repair) and progress go to the callbacks. Nothing patient-identifying is
// ever passed to a callback or put in an error.

#include <functional>
#include <memory>
#include <string>

#include "slabcast/proto/Result.hpp"
#include "volume/Volume.hpp"

namespace slabcast::volume {

// A DICOM load (in the child process, DicomReaderProcess.hpp) that runs longer is stopped and is an
// error naming the file it was on. Overridden by LoadOptions::dicomTimeLimitS or
// $SLABCAST_DICOM_TIME_LIMIT_S.
inline constexpr double DEFAULT_DICOM_TIME_LIMIT_S = 600;

struct LoadOptions {
    std::function<void(double fraction, const std::string& what)> progress;  // fraction in [0, 1]
    std::function<void(const std::string& message)> warn;
    // Called with each file's path just before GDCM reads it (the DICOM child reports it, so that a
    // crash can name the file).
    std::function<void(const std::string& file)> reading;
    std::string dicomReader;     // slabcast-dicom-reader's path; empty: found (DicomReaderProcess.hpp)
    double dicomTimeLimitS = 0;  // 0: DEFAULT_DICOM_TIME_LIMIT_S or the environment's

    // What every loader does with a warning: passes it to `warn`, when one is set.
    void warning(const std::string& message) const {
        if (warn) {
            warn(message);
        }
    }
};

proto::Result<std::shared_ptr<const Volume>> loadVolume(const std::string& source,
                                                        const LoadOptions& options = {});

}  // namespace slabcast::volume
