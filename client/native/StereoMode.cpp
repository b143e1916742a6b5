#include "StereoMode.hpp"

#include <array>
#include <utility>

namespace slabcast::viewer {

namespace {

constexpr std::array<std::pair<StereoMode, std::string_view>, 9> MODE_NAMES{{
    {StereoMode::QuadBuffer, "quad-buffer"},
    {StereoMode::RowInterlaced, "row-interlaced"},
    {StereoMode::ColumnInterlaced, "column-interlaced"},
    {StereoMode::SideBySide, "side-by-side"},
    {StereoMode::TopBottom, "top-bottom"},
    {StereoMode::Anaglyph, "anaglyph"},
    {StereoMode::Checkerboard, "checkerboard"},
    {StereoMode::LeftOnly, "left"},
    {StereoMode::RightOnly, "right"},
}};

constexpr std::array<std::pair<AnaglyphMask, std::string_view>, 3> MASK_NAMES{{
    {AnaglyphMask::RedCyan, "red-cyan"},
    {AnaglyphMask::GreenMagenta, "green-magenta"},
    {AnaglyphMask::AmberBlue, "amber-blue"},
}};

}  // namespace

std::string_view stereoModeName(StereoMode mode) {
    for (const auto& [m, name] : MODE_NAMES) {
        if (m == mode) {
            return name;
        }
    }
    return "?";
}

std::optional<StereoMode> stereoModeFromName(std::string_view name) {
    for (const auto& [m, n] : MODE_NAMES) {
        if (n == name) {
            return m;
        }
    }
    return std::nullopt;
}

const std::vector<StereoMode>& allStereoModes() {
    static const std::vector<StereoMode> modes = [] {
        std::vector<StereoMode> v;
        for (const auto& [m, name] : MODE_NAMES) {
            v.push_back(m);
        }
        return v;
    }();
    return modes;
}

std::string_view anaglyphMaskName(AnaglyphMask mask) {
    for (const auto& [m, name] : MASK_NAMES) {
        if (m == mask) {
            return name;
        }
    }
    return "?";
}

std::optional<AnaglyphMask> anaglyphMaskFromName(std::string_view name) {
    for (const auto& [m, n] : MASK_NAMES) {
        if (n == name) {
            return m;
        }
    }
    return std::nullopt;
}

}  // namespace slabcast::viewer
