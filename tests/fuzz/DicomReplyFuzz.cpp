// What the server reads back from the DICOM child process (volume/DicomReaderWire): a child that
// crashed mid-write or misbehaves must give an error, never an out-of-bounds write or a huge
// allocation. The input is fed in two pieces, split where its first byte says, as a pipe would.
#include <cstddef>
#include <cstdint>

#include "volume/DicomReaderWire.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    slabcast::volume::DicomReplyParser parser;
    const std::size_t split = size == 0 ? 0 : data[0] % size;
    if (parser.feed(data, split)) {
        (void)parser.feed(data + split, size - split);
    }
    (void)parser.finish();
    return 0;
}
