#include "OiioWarmUp.hpp"

#include <cstdint>
#include <mutex>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

namespace slabcast::payload {

namespace {

// OpenImageIO's own API, not ImageEncoder's or ImageDecoder's, which call warmUpOiio(): a write
// of a blank 8x8 image to memory and its read back. Failures are ignored: the pair's own encode or
// decode reports them.
void writeAndRead(const char* name, OIIO::TypeDesc type) {
    std::vector<unsigned char> bytes;
    {
        OIIO::Filesystem::IOVecOutput proxy(bytes);
        auto out = OIIO::ImageOutput::create(name, &proxy);
        if (!out) {
            return;
        }
        OIIO::ImageSpec spec(8, 8, 1, type);
        spec.attribute("CompressionQuality", 90);
        const std::vector<std::uint16_t> pixels(64, 0);
        if (!out->open(name, spec) || !out->write_image(type, pixels.data()) || !out->close()) {
            return;
        }
    }
    OIIO::Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
    auto in = OIIO::ImageInput::open(name, nullptr, &proxy);
    if (in) {
        std::vector<std::uint16_t> back(64);
        (void)in->read_image(0, 0, 0, 1, type, back.data());
    }
}

}  // namespace

void warmUpOiio() {
    static std::once_flag once;
    std::call_once(once, [] {
        writeAndRead("pair.jpg", OIIO::TypeDesc::UINT8);
        writeAndRead("pair.png", OIIO::TypeDesc::UINT8);
        writeAndRead("pair.png", OIIO::TypeDesc::UINT16);
        (void)OIIO::geterror();  // nothing of the warm-up's is left for a caller's message
    });
}

}  // namespace slabcast::payload
