#pragma once
// Writing stereo pairs to image files through OpenImageIO: each eye as grey, a red-cyan anaglyph
// (red = left, green and blue = right) or side-by-side (left | right). Files are written whole or not
// at all (payload::writeImageFile).

#include <string>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::app {

enum class Composition { Grey, Anaglyph, SideBySide };

// eye is used for Grey; both eyes for the others. The format follows the extension (.png, .tif, ...).
proto::Result<void> writeImage(const std::string& path, const payload::StereoPair& pair,
                               Composition composition, bool leftEye = true);

}  // namespace slabcast::app
