#pragma once
// Writes one eye's grey image as a PNG of its own depth (8 or 16 bits) through OpenImageIO, whole or
// not at all: into a temporary name beside the target, renamed on success. Any thread.

#include <string>

#include "render/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::viewer {

proto::Result<void> writeGreyPng(const std::string& path, const render::GreyImage& image);

// RGB8, rows from the top (screenshots of the window).
proto::Result<void> writeRgbPng(const std::string& path, int width, int height, const unsigned char* rgb);

}  // namespace slabcast::viewer
