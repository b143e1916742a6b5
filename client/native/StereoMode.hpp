#pragma once
// How a pair is put on the screen. The names are the command line's (--stereo) and the overlay's.
// Pure; any thread.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace slabcast::viewer {

enum class StereoMode {
    QuadBuffer,     // frame-sequential through the display's stereo visual (shutter glasses)
    RowInterlaced,  // even screen rows left, odd rows right (passive polarised displays)
    ColumnInterlaced,
    SideBySide,  // left | right, each squeezed to half the width (3-D TVs)
    TopBottom,
    Anaglyph,      // colour glasses; which colours is the AnaglyphMask
    Checkerboard,  // (x + y) even: left
    LeftOnly,
    RightOnly,
};

// Which colour channels each eye goes to in anaglyph mode.
enum class AnaglyphMask { RedCyan, GreenMagenta, AmberBlue };

std::string_view stereoModeName(StereoMode mode);
std::optional<StereoMode> stereoModeFromName(std::string_view name);
const std::vector<StereoMode>& allStereoModes();

std::string_view anaglyphMaskName(AnaglyphMask mask);
std::optional<AnaglyphMask> anaglyphMaskFromName(std::string_view name);

}  // namespace slabcast::viewer
