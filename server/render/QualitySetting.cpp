#include "render/QualitySetting.hpp"

#include <algorithm>

namespace slabcast::render {

std::string describe(const QualitySetting& s) {
    std::string out = s.refines() ? "refine 1/" + std::to_string(s.scale) + " at " +
                                        std::to_string(s.refineCounts) + " counts"
                                  : "scale 1/" + std::to_string(s.scale);
    if (s.planeStep > 1) {
        out += ", planes 1/" + std::to_string(s.planeStep);
    }
    if (s.slicePlanes) {
        out += ", slice knots";
    }
    if (s.windowCulled) {
        out += ", window culled";
    }
    return out;
}

std::string name(const QualitySetting& s) {
    const std::string knots = std::string(s.slicePlanes ? "k" : "") + (s.windowCulled ? "w" : "");
    if (s.refines()) {
        return "s" + std::to_string(s.scale) + "r" + std::to_string(s.refineCounts) +
               (s.planeStep > 1 ? "p" + std::to_string(s.planeStep) : "") + knots;
    }
    return "s" + std::to_string(s.scale) + "p" + std::to_string(s.planeStep) + knots;
}

namespace {

// The decimal number at the front of text (1 to 3 digits, no leading zero), consumed; -1 if none.
int takeNumber(std::string_view& text) {
    std::size_t digits = 0;
    while (digits < text.size() && digits < 4 && text[digits] >= '0' && text[digits] <= '9') {
        ++digits;
    }
    if (digits == 0 || digits > 3 || (digits > 1 && text[0] == '0')) {
        return -1;
    }
    int value = 0;
    for (std::size_t i = 0; i < digits; ++i) {
        value = value * 10 + (text[i] - '0');
    }
    text.remove_prefix(digits);
    return value;
}

// Consumes `c` at the front of text.
bool take(std::string_view& text, char c) {
    if (text.empty() || text[0] != c) {
        return false;
    }
    text.remove_prefix(1);
    return true;
}

}  // namespace

std::optional<QualitySetting> parseName(std::string_view text) {
    QualitySetting s;
    if (!take(text, 's') || (s.scale = takeNumber(text), s.scale != 1 && s.scale != 2 && s.scale != 4)) {
        return std::nullopt;
    }
    const bool refined = take(text, 'r');
    if (refined) {
        s.refineCounts = takeNumber(text);
        if (s.scale == 1 || s.refineCounts < 1 || s.refineCounts > 255) {
            return std::nullopt;
        }
    }
    // A refined name carries its plane step only when it is over 1 (name()).
    if (take(text, 'p')) {
        s.planeStep = takeNumber(text);
        if (s.planeStep < 1 || s.planeStep > 8 || (refined && s.planeStep == 1)) {
            return std::nullopt;
        }
    } else if (!refined) {
        return std::nullopt;
    }
    s.slicePlanes = take(text, 'k');
    s.windowCulled = take(text, 'w');
    if (!text.empty()) {
        return std::nullopt;
    }
    return s;
}

proto::View applySetting(const proto::View& view, const QualitySetting& s) {
    proto::View v = view;
    const int scale = s.refines() ? 1 : std::max(1, s.scale);
    v.image.width = std::max(1, view.image.width / scale);
    v.image.height = std::max(1, view.image.height / scale);
    if (s.planeStep > 1) {
        // 0.01 is the schema's least samples_per_slice (messages.json view.slab).
        v.slab.samplesPerSlice = std::max(0.01, view.slab.samplesPerSlice / s.planeStep);
    }
    return v;
}

RenderOptions renderOptions(const QualitySetting& s, RenderOptions base) {
    base.refineScale = s.refines() ? s.scale : 1;
    base.refineCounts = s.refines() ? s.refineCounts : 0;
    base.slicePlanes = s.slicePlanes;
    base.windowCulled = s.windowCulled;
    return base;
}

}  // namespace slabcast::render
