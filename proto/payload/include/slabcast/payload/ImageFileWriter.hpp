#pragma once
// Writes images to files through OpenImageIO, whole or not at all: into a temporary name in the
// target's folder, renamed over the target on success, so a reader never sees half a file. The format
// follows the target's extension (.png, .tif, ...). Any thread; two writers of the same path race only
// in which one's rename lands last.

#include <string>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::payload {

// Interleaved pixels, rows from the top: channels values a pixel, each a uint8_t (bits 8) or a uint16_t
// in host order (bits 16).
struct PixelBuffer {
    int width = 0;
    int height = 0;
    int channels = 1;
    int bits = 8;
    const void* data = nullptr;
};

// software, when not empty, goes into the file's "Software" metadata.
proto::Result<void> writeImageFile(const std::string& path, const PixelBuffer& pixels,
                                   const std::string& software = {});

// One eye as a grey image of its own depth (8 or 16 bits).
proto::Result<void> writeGreyImage(const std::string& path, const GreyImage& image,
                                   const std::string& software = {});

// Fails early (before any rendering) when the path's folder does not exist, the path is a folder or
// its extension has no OpenImageIO writer.
proto::Result<void> checkImageWritable(const std::string& path);

}  // namespace slabcast::payload
