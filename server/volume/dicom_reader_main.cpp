// slabcast-dicom-reader PATH: the DICOM child process (DicomReaderProcess.hpp). Loads the series at
// PATH (a folder or one file) with GDCM in this process and writes the reply (DicomReaderWire.hpp) to
// stdout. If GDCM aborts on a corrupt file, only this process dies; the last 'F' record it sent
// names the file. Exit status 0 after any complete reply (a volume or an error), 2 on bad usage.

#include <sys/prctl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <exception>
#include <new>

#include "volume/DicomReaderWire.hpp"
#include "volume/DicomSeriesLoader.hpp"

namespace {

using namespace slabcast;

// Three copies of the largest volume the parser accepts (the volume, GDCM's slice buffers and
// headroom): a header that talks the reader into more is refused by the allocator, not the kernel's
// OOM killer. Address sanitizer reserves terabytes of shadow, so sanitized builds go without.
constexpr rlim_t ADDRESS_SPACE_LIMIT_BYTES =
    3 * volume::DicomReaderLimits::MAX_VOXELS * sizeof(int16_t) + (rlim_t{1} << 30);

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: slabcast-dicom-reader PATH (a DICOM series folder or file)\n");
        return 2;
    }
    // The reader outlives no parent: if the server dies mid-load, so does its reader.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() == 1) {
        return 1;
    }
#ifndef SLABCAST_SANITIZED
    const rlimit limit{ADDRESS_SPACE_LIMIT_BYTES, ADDRESS_SPACE_LIMIT_BYTES};
    ::setrlimit(RLIMIT_AS, &limit);
#endif
    const volume::DicomReplyWriter reply(STDOUT_FILENO);
    volume::LoadOptions options;
    options.progress = [&](double fraction, const std::string& what) { reply.progress(fraction, what); };
    options.warn = [&](const std::string& message) { reply.warning(message); };
    options.reading = [&](const std::string& file) { reply.file(file); };
    try {
        auto loaded = volume::loadDicomSeriesInProcess(argv[1], options);
        if (loaded) {
            reply.volume(**loaded);
        } else {
            reply.error(loaded.error());
        }
    } catch (const std::bad_alloc&) {
        reply.error(proto::makeError(proto::ErrorCode::TooLarge,
                                     std::string(argv[1]) + ": out of memory loading the series"));
    } catch (const std::exception& e) {
        reply.error(proto::makeError(proto::ErrorCode::Internal,
                                     std::string(argv[1]) + ": unexpected failure: " + e.what()));
    }
    return 0;
}
