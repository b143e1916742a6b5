#include "session/StreamSettings.hpp"

#include <nlohmann/json.hpp>

namespace slabcast::session {

void applySettings(StreamSettings& s, const nlohmann::json& m) {
    // A fixed interactive scale or plane step asked for without a target replaces the targets (the
    // server's default one included): the last thing the client asked for wins.
    if ((m.contains("interactive_scale") || m.contains("interactive_plane_step") ||
         m.contains("interactive_refine_counts") || m.contains("interactive_slice_knots") ||
         m.contains("interactive_window_cull")) &&
        !m.contains("interactive_target_ms") && !m.contains("max_error_counts")) {
        s.interactiveTargetMs.reset();
        s.maxErrorCounts.reset();
    }
    if (m.contains("encoding")) {
        s.finalEncoding =
            proto::encodingFromName(m.at("encoding").get<std::string>()).value_or(s.finalEncoding);
    }
    if (m.contains("interactive_encoding")) {
        s.interactiveEncoding = proto::encodingFromName(m.at("interactive_encoding").get<std::string>())
                                    .value_or(s.interactiveEncoding);
    }
    if (m.contains("jpeg_quality")) {
        s.jpegQuality = static_cast<int>(m.at("jpeg_quality").get<double>());
    }
    if (m.contains("interactive")) {
        s.interactive = m.at("interactive").get<bool>();
    }
    if (m.contains("interactive_scale")) {
        s.interactiveScale = static_cast<int>(m.at("interactive_scale").get<double>());
    }
    if (m.contains("interactive_plane_step")) {
        s.interactivePlaneStep = static_cast<int>(m.at("interactive_plane_step").get<double>());
    }
    if (m.contains("interactive_refine_counts")) {
        s.interactiveRefineCounts = static_cast<int>(m.at("interactive_refine_counts").get<double>());
    }
    if (m.contains("interactive_slice_knots")) {
        s.interactiveSliceKnots = m.at("interactive_slice_knots").get<bool>();
    }
    if (m.contains("interactive_window_cull")) {
        s.interactiveWindowCull = m.at("interactive_window_cull").get<bool>();
    }
    auto optionalNumber = [&](const char* name, std::optional<double>& out) {
        if (m.contains(name)) {
            const auto& v = m.at(name);
            out = v.is_null() ? std::nullopt : std::optional<double>(v.get<double>());
        }
    };
    optionalNumber("interactive_target_ms", s.interactiveTargetMs);
    optionalNumber("max_error_counts", s.maxErrorCounts);
}

nlohmann::json settingsToJson(const StreamSettings& s) {
    return {{"encoding", std::string(proto::encodingName(s.finalEncoding))},
            {"interactive_encoding", std::string(proto::encodingName(s.interactiveEncoding))},
            {"jpeg_quality", s.jpegQuality},
            {"interactive", s.interactive},
            {"interactive_scale", s.interactiveScale},
            {"interactive_plane_step", s.interactivePlaneStep},
            {"interactive_refine_counts", s.interactiveRefineCounts},
            {"interactive_slice_knots", s.interactiveSliceKnots},
            {"interactive_window_cull", s.interactiveWindowCull},
            {"interactive_target_ms",
             s.interactiveTargetMs ? nlohmann::json(*s.interactiveTargetMs) : nlohmann::json()},
            {"max_error_counts", s.maxErrorCounts ? nlohmann::json(*s.maxErrorCounts) : nlohmann::json()}};
}

}  // namespace slabcast::session
