#include "slabcast/proto/ProtocolDefinition.hpp"

#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "slabcast_proto_embedded.hpp"

namespace slabcast::proto {

using nlohmann::json;

namespace {

struct Parsed {
    json doc;
    Endpoint endpoint;
    std::vector<WindowPreset> presets;
    std::vector<LimitSpec> limits;
    std::vector<std::string> encodingNames;
    std::vector<bool> encodingLossless;
};

const Parsed& parsed() {
    static const Parsed instance = [] {
        Parsed p;
        p.doc = json::parse(embedded::messages_json);
        const json& e = p.doc.at("endpoint");
        p.endpoint = {e.at("path"),
                      e.at("subprotocol"),
                      e.at("token_query_parameter"),
                      e.at("token_subprotocol_prefix"),
                      e.at("volume_query_parameter"),
                      e.at("reconnect_first_ms"),
                      e.at("reconnect_max_ms")};
        for (const auto& preset : p.doc.at("presets")) {
            WindowPreset w{preset.at("name"), preset.at("level"), preset.at("width"), std::nullopt,
                           std::nullopt};
            if (preset.contains("mode")) {
                w.mode = preset.at("mode").get<std::string>();
            }
            if (preset.contains("thickness_mm")) {
                w.thicknessMm = preset.at("thickness_mm").get<double>();
            }
            p.presets.push_back(std::move(w));
        }
        for (const auto& [name, value] : p.doc.at("limits").items()) {
            if (!value.is_object()) {
                continue;  // "doc"
            }
            p.limits.push_back({name, value.at("default"), value.at("min"), value.at("max"),
                                value.value("unit", ""), value.value("doc", "")});
        }
        p.encodingNames.resize(ENCODING_COUNT);
        p.encodingLossless.resize(ENCODING_COUNT);
        for (const auto& enc : p.doc.at("encodings")) {
            const int id = enc.at("id");
            if (id < 0 || id >= ENCODING_COUNT) {
                throw std::logic_error("messages.json encoding id without a C++ enum value: " +
                                       std::to_string(id));
            }
            p.encodingNames[id] = enc.at("name");
            p.encodingLossless[id] = enc.at("lossless");
        }
        return p;
    }();
    return instance;
}

}  // namespace

const json& protocolDefinition() {
    return parsed().doc;
}

int protocolVersion() {
    return parsed().doc.at("protocol_version");
}

std::chrono::milliseconds keyframeInterval() {
    static const auto interval = std::chrono::milliseconds(
        parsed().doc.at("messages").at("client").at("keyframe").at("keyframe_interval_ms").get<int>());
    return interval;
}

const Endpoint& endpoint() {
    return parsed().endpoint;
}

std::string_view encodingName(Encoding encoding) {
    return parsed().encodingNames.at(static_cast<int>(encoding));
}

const std::vector<std::string>& encodingNames() {
    return parsed().encodingNames;
}

int maxJsonDepth() {
    static const int depth = protocolDefinition().at("messages").at("max_json_depth").get<int>();
    return depth;
}

std::optional<Encoding> encodingFromName(std::string_view name) {
    const auto& names = parsed().encodingNames;
    for (int i = 0; i < ENCODING_COUNT; ++i) {
        if (names[i] == name) {
            return static_cast<Encoding>(i);
        }
    }
    return std::nullopt;
}

std::optional<Encoding> encodingFromId(int id) {
    if (id < 0 || id >= ENCODING_COUNT) {
        return std::nullopt;
    }
    return static_cast<Encoding>(id);
}

bool encodingIsLossless(Encoding encoding) {
    return parsed().encodingLossless.at(static_cast<int>(encoding));
}

const std::vector<WindowPreset>& windowPresets() {
    return parsed().presets;
}

json presetViewPatch(const WindowPreset& preset) {
    json patch = {{"window", {{"level", preset.level}, {"width", preset.width}}}};
    if (preset.mode) {
        patch["mode"] = *preset.mode;
    }
    if (preset.thicknessMm) {
        patch["slab"] = {{"thickness_mm", *preset.thicknessMm}};
    }
    return patch;
}

std::optional<WindowPreset> findWindowPreset(std::string_view name) {
    for (const auto& p : parsed().presets) {
        if (p.name == name) {
            return p;
        }
    }
    return std::nullopt;
}

const std::vector<LimitSpec>& limitSpecs() {
    return parsed().limits;
}

const LimitSpec& limitSpec(std::string_view name) {
    for (const auto& l : parsed().limits) {
        if (l.name == name) {
            return l;
        }
    }
    throw std::out_of_range("messages.json defines no limit " + std::string(name));
}

Result<void> checkLimit(std::string_view name, double value) {
    const LimitSpec& spec = limitSpec(name);
    if (!(value >= spec.min && value <= spec.max)) {
        std::ostringstream out;
        out << spec.name << " must be in [" << spec.min << ", " << spec.max << "]"
            << (spec.unit.empty() ? "" : " ") << spec.unit << ", got " << value;
        return makeError(ErrorCode::OutOfRange, out.str());
    }
    return {};
}

}  // namespace slabcast::proto
