#include "slabcast/payload/ImageFileWriter.hpp"

#include <atomic>
#include <filesystem>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <unistd.h>

namespace slabcast::payload {

namespace fs = std::filesystem;
using proto::ErrorCode;
using proto::makeError;

namespace {

// Unique per process and call, so concurrent writers (the viewer's screenshots and snapshots, two
// processes sharing an output folder) never write into each other's temporary file.
std::string temporaryName(const std::string& path) {
    static std::atomic<unsigned> counter{0};
    return path + ".partial-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
}

bool consistent(const PixelBuffer& pixels) {
    return pixels.width > 0 && pixels.height > 0 && pixels.channels > 0 &&
           (pixels.bits == 8 || pixels.bits == 16) && pixels.data != nullptr;
}

}  // namespace

proto::Result<void> writeImageFile(const std::string& path, const PixelBuffer& pixels,
                                   const std::string& software) {
    if (!consistent(pixels)) {
        return makeError(ErrorCode::Internal, "writeImageFile: empty or inconsistent image for " + path);
    }
    // The writer is chosen by the target's extension; the temporary name has none it could go by.
    auto out = OIIO::ImageOutput::create(path);
    if (!out) {
        return makeError(ErrorCode::Unsupported, path + ": no image writer (" + OIIO::geterror() + ")");
    }
    const OIIO::TypeDesc type = pixels.bits == 16 ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8;
    OIIO::ImageSpec spec(pixels.width, pixels.height, pixels.channels, type);
    if (!software.empty()) {
        spec.attribute("Software", software);
    }
    const std::string temporary = temporaryName(path);
    std::error_code ec;
    if (!out->open(temporary, spec)) {
        const std::string why = out->geterror();
        fs::remove(temporary, ec);
        return makeError(ErrorCode::IoError, path + ": " + why);
    }
    const bool written = out->write_image(type, pixels.data);
    const std::string writeError = written ? "" : out->geterror();
    const bool closed = out->close();
    if (!written || !closed) {
        const std::string why = written ? out->geterror() : writeError;
        fs::remove(temporary, ec);
        return makeError(ErrorCode::IoError, path + ": " + why);
    }
    fs::rename(temporary, path, ec);
    if (ec) {
        fs::remove(temporary, ec);
        return makeError(ErrorCode::IoError, path + ": rename failed: " + ec.message());
    }
    return {};
}

proto::Result<void> writeGreyImage(const std::string& path, const GreyImage& image,
                                   const std::string& software) {
    if (image.pixels.size() !=
        static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height)) {
        return makeError(ErrorCode::Internal, "writeGreyImage: inconsistent image for " + path);
    }
    if (image.bits == 16) {
        return writeImageFile(path, {image.width, image.height, 1, 16, image.pixels.data()}, software);
    }
    const std::vector<uint8_t> bytes(image.pixels.begin(), image.pixels.end());
    return writeImageFile(path, {image.width, image.height, 1, 8, bytes.data()}, software);
}

proto::Result<void> checkImageWritable(const std::string& path) {
    const fs::path p(path);
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
        return makeError(ErrorCode::NotFound, path + ": folder " + dir.string() + " does not exist");
    }
    if (fs::is_directory(p, ec)) {
        return makeError(ErrorCode::IoError, path + ": is a folder");
    }
    auto out = OIIO::ImageOutput::create(path);
    if (!out) {
        return makeError(ErrorCode::Unsupported,
                         path + ": no image writer for this extension (" + OIIO::geterror() + ")");
    }
    return {};
}

}  // namespace slabcast::payload
