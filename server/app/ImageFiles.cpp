#include "app/ImageFiles.hpp"

#include <cstdio>
#include <filesystem>
#include <vector>

#include <OpenImageIO/imageio.h>

namespace slabcast::app {

namespace fs = std::filesystem;
using proto::ErrorCode;
using proto::makeError;

proto::Result<void> checkWritable(const std::string& path) {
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

proto::Result<void> writeImage(const std::string& path, const render::StereoPair& pair,
                               Composition composition, bool leftEye) {
    const render::GreyImage& l = pair.left;
    const render::GreyImage& r = pair.right;
    const int w = composition == Composition::SideBySide ? l.width * 2 : l.width;
    const int h = l.height;
    const int channels = composition == Composition::Anaglyph ? 3 : 1;
    const bool sixteen = l.bits == 16;

    std::vector<uint16_t> pixels(static_cast<std::size_t>(w) * h * channels);
    for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
            uint16_t* px = &pixels[(static_cast<std::size_t>(v) * w + u) * channels];
            switch (composition) {
                case Composition::Grey:
                    px[0] = (leftEye ? l : r).at(u, v);
                    break;
                case Composition::SideBySide:
                    px[0] = u < l.width ? l.at(u, v) : r.at(u - l.width, v);
                    break;
                case Composition::Anaglyph:
                    px[0] = l.at(u, v);
                    px[1] = px[2] = r.at(u, v);
                    break;
            }
        }
    }
    std::vector<uint8_t> bytes;
    if (!sixteen) {
        bytes.assign(pixels.begin(), pixels.end());
    }

    const std::string tmp = path + ".partial";
    auto out = OIIO::ImageOutput::create(path);
    if (!out) {
        return makeError(ErrorCode::Unsupported, path + ": " + OIIO::geterror());
    }
    OIIO::ImageSpec spec(w, h, channels, sixteen ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8);
    spec.attribute("Software", "slabcast-render");
    if (!out->open(tmp, spec)) {
        return makeError(ErrorCode::IoError, path + ": " + out->geterror());
    }
    const bool ok = sixteen ? out->write_image(OIIO::TypeDesc::UINT16, pixels.data())
                            : out->write_image(OIIO::TypeDesc::UINT8, bytes.data());
    const std::string writeError = ok ? "" : out->geterror();
    if (!out->close() || !ok) {
        std::remove(tmp.c_str());
        return makeError(ErrorCode::IoError, path + ": " + (ok ? out->geterror() : writeError));
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        std::remove(tmp.c_str());
        return makeError(ErrorCode::IoError, path + ": rename failed: " + ec.message());
    }
    return {};
}

}  // namespace slabcast::app
