#pragma once
// How one session's pairs are made and encoded (the "settings" message). Plain data.

#include <optional>

#include <nlohmann/json_fwd.hpp>

#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::session {

struct StreamSettings {
    proto::Encoding finalEncoding = proto::Encoding::ZstdDelta;
    proto::Encoding interactiveEncoding = proto::Encoding::Jpeg;
    int jpegQuality = 85;                // [1, 100]
    bool interactive = true;             // false: every pair is final quality
    int interactiveScale = 2;            // 1, 2 or 4: interactive pairs at 1/scale of the view's image size
    int interactivePlaneStep = 1;        // interactive pairs cast every k-th plane
    int interactiveRefineCounts = 0;     // > 0: refined interactive pairs (render/QualitySetting.hpp)
    bool interactiveSliceKnots = false;  // interactive pairs sample each slice once (cpu/SliceKnots.hpp)
    bool interactiveWindowCull = false;  // interactive casts skip what the window hides (cpu/CastPlan.hpp)
    // Adaptive interactive quality (session/QualityLadder.hpp); unset: the fixed scale and step above.
    std::optional<double> interactiveTargetMs;
    std::optional<double> maxErrorCounts;

    bool operator==(const StreamSettings&) const = default;
};

// Applies a checked settings message (MessageCodec has checked every field's type and range).
void applySettings(StreamSettings& settings, const nlohmann::json& message);

nlohmann::json settingsToJson(const StreamSettings& settings);

}  // namespace slabcast::session
