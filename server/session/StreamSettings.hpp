#pragma once
// How one session's pairs are made and encoded (the "settings" message). Plain data. Every field's
// default is messages.json's (proto/SettingsSchema.hpp), but the targets: a plain StreamSettings has
// none, and serverDefaults() has the schema's (a 33 ms frame-time target), which a server without
// options starts its sessions with.

#include <optional>

#include <nlohmann/json_fwd.hpp>

#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::session {

// A setting's default in messages.json, as the member's type (the settings' table checks each).
proto::Encoding defaultEncoding(const char* name);
int defaultInteger(const char* name);
bool defaultBoolean(const char* name);

struct StreamSettings {
    proto::Encoding finalEncoding = defaultEncoding("encoding");
    proto::Encoding interactiveEncoding = defaultEncoding("interactive_encoding");
    // Finals on a slow link (SessionSlots::SLOW_LINK_BYTES_PER_S), if the client decodes one.
    std::optional<proto::Encoding> slowLinkEncoding;
    int jpegQuality = defaultInteger("jpeg_quality");
    bool interactive = defaultBoolean("interactive");  // false: every pair is final quality
    int interactiveScale =
        defaultInteger("interactive_scale");  // interactive pairs at 1/scale of the image size
    int interactivePlaneStep = defaultInteger("interactive_plane_step");  // every k-th plane
    int interactiveRefineCounts =
        defaultInteger("interactive_refine_counts");                         // > 0: render/QualitySetting.hpp
    bool interactiveSliceKnots = defaultBoolean("interactive_slice_knots");  // cpu/SliceKnots.hpp
    bool interactiveWindowCull = defaultBoolean("interactive_window_cull");  // cpu/CastPlan.hpp
    // Adaptive interactive quality (session/QualityLadder.hpp); unset: the fixed scale and step above.
    std::optional<double> interactiveTargetMs;
    std::optional<double> maxErrorCounts;

    // The schema's defaults, targets included: what a server without options starts sessions with.
    static StreamSettings serverDefaults();

    bool operator==(const StreamSettings&) const = default;
};

// Applies a checked settings message (MessageCodec has checked every field's type and range).
void applySettings(StreamSettings& settings, const nlohmann::json& message);

nlohmann::json settingsToJson(const StreamSettings& settings);

}  // namespace slabcast::session
