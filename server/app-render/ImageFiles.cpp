#include "app-render/ImageFiles.hpp"

#include <vector>

#include "slabcast/payload/ImageFileWriter.hpp"

namespace slabcast::app {

proto::Result<void> writeImage(const std::string& path, const payload::StereoPair& pair,
                               Composition composition, bool leftEye) {
    const payload::GreyImage& l = pair.left;
    const payload::GreyImage& r = pair.right;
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
    if (sixteen) {
        return payload::writeImageFile(path, {w, h, channels, 16, pixels.data()}, "slabcast-render");
    }
    const std::vector<uint8_t> bytes(pixels.begin(), pixels.end());
    return payload::writeImageFile(path, {w, h, channels, 8, bytes.data()}, "slabcast-render");
}

}  // namespace slabcast::app
