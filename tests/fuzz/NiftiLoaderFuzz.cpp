// The NIfTI-1 loader on any file content (.nii; gzip is niftilib's, not ours).
#include <cstddef>
#include <cstdint>

#include "FuzzFile.hpp"
#include "volume/NiftiLoader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    (void)slabcast::volume::loadNifti(slabcast::fuzz::writeFuzzFile(data, size, ".nii"), {});
    return 0;
}
