#include "PngWriter.hpp"

#include <filesystem>
#include <vector>

#include <OpenImageIO/imageio.h>

namespace slabcast::viewer {

using proto::ErrorCode;
using proto::makeError;

namespace {

proto::Result<void> writeAtomically(const std::string& path, const OIIO::ImageSpec& spec,
                                    const void* pixels) {
    const std::string temporary = path + ".part.png";
    auto out = OIIO::ImageOutput::create(temporary);
    if (!out) {
        return makeError(ErrorCode::IoError, "OIIO ImageOutput::create " + path + ": " + OIIO::geterror());
    }
    if (!out->open(temporary, spec) || !out->write_image(spec.format, pixels) || !out->close()) {
        const std::string why = out->geterror();
        std::error_code ec;
        std::filesystem::remove(temporary, ec);
        return makeError(ErrorCode::IoError, "OIIO write " + path + ": " + why);
    }
    std::error_code ec;
    std::filesystem::rename(temporary, path, ec);
    if (ec) {
        std::filesystem::remove(temporary, ec);
        return makeError(ErrorCode::IoError, "rename to " + path + ": " + ec.message());
    }
    return {};
}

}  // namespace

proto::Result<void> writeGreyPng(const std::string& path, const render::GreyImage& image) {
    if (image.width <= 0 || image.height <= 0 ||
        image.pixels.size() !=
            static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height)) {
        return makeError(ErrorCode::Internal, "writeGreyPng: empty or inconsistent image for " + path);
    }
    if (image.bits == 16) {
        OIIO::ImageSpec spec(image.width, image.height, 1, OIIO::TypeDesc::UINT16);
        return writeAtomically(path, spec, image.pixels.data());
    }
    std::vector<unsigned char> bytes(image.pixels.begin(), image.pixels.end());
    OIIO::ImageSpec spec(image.width, image.height, 1, OIIO::TypeDesc::UINT8);
    return writeAtomically(path, spec, bytes.data());
}

proto::Result<void> writeRgbPng(const std::string& path, int width, int height, const unsigned char* rgb) {
    OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
    return writeAtomically(path, spec, rgb);
}

}  // namespace slabcast::viewer
