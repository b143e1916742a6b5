#pragma once
// Writing stereo pairs to image files through OpenImageIO: each eye as grey, a red-cyan anaglyph
// (red = left, green and blue = right) or side-by-side (left | right). Files are written whole or not
// at all: into a temporary name beside the target, renamed on success.

#include <string>

#include "render/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::app {

enum class Composition { Grey, Anaglyph, SideBySide };

// eye is used for Grey; both eyes for the others. The format follows the extension (.png, .tif, ...).
proto::Result<void> writeImage(const std::string& path, const render::StereoPair& pair,
                               Composition composition, bool leftEye = true);

// Fails early (before any rendering) when a path's folder does not exist or the extension has no
// OpenImageIO writer.
proto::Result<void> checkWritable(const std::string& path);

}  // namespace slabcast::app
