// The NRRD loader on any file content (an attached-header .nrrd).
#include <cstddef>
#include <cstdint>

#include "FuzzFile.hpp"
#include "volume/NrrdLoader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    (void)slabcast::volume::loadNrrd(slabcast::fuzz::writeFuzzFile(data, size, ".nrrd"), {});
    return 0;
}
