#include "session/StreamSettings.hpp"

#include <nlohmann/json.hpp>

namespace slabcast::session {

void applySettings(StreamSettings& s, const nlohmann::json& m) {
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
}

nlohmann::json settingsToJson(const StreamSettings& s) {
    return {{"encoding", std::string(proto::encodingName(s.finalEncoding))},
            {"interactive_encoding", std::string(proto::encodingName(s.interactiveEncoding))},
            {"jpeg_quality", s.jpegQuality},
            {"interactive", s.interactive},
            {"interactive_scale", s.interactiveScale}};
}

}  // namespace slabcast::session
