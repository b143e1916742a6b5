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

struct LoadOptions {
    std::function<void(double fraction, const std::string& what)> progress;  // fraction in [0, 1]
    std::function<void(const std::string& message)> warn;
};

proto::Result<std::shared_ptr<const Volume>> loadVolume(const std::string& source,
                                                        const LoadOptions& options = {});

}  // namespace slabcast::volume
