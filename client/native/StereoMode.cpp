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

// Both tables are read both ways: an enum's name for the overlay and --help, and the enum a
// command-line name means.
template <typename E, std::size_t N>
std::string_view nameIn(const std::array<std::pair<E, std::string_view>, N>& table, E value) {
    for (const auto& [v, name] : table) {
        if (v == value) {
            return name;
        }
    }
    return "?";
}

template <typename E, std::size_t N>
std::optional<E> valueIn(const std::array<std::pair<E, std::string_view>, N>& table, std::string_view name) {
    for (const auto& [v, n] : table) {
        if (n == name) {
            return v;
        }
    }
    return std::nullopt;
}

}  // namespace

std::string_view stereoModeName(StereoMode mode) {
    return nameIn(MODE_NAMES, mode);
}

std::optional<StereoMode> stereoModeFromName(std::string_view name) {
    return valueIn(MODE_NAMES, name);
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
    return nameIn(MASK_NAMES, mask);
}

std::optional<AnaglyphMask> anaglyphMaskFromName(std::string_view name) {
    return valueIn(MASK_NAMES, name);
}

}  // namespace slabcast::viewer
