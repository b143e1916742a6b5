#include "slabcast/proto/SettingsSchema.hpp"

#include <stdexcept>

#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::proto {

namespace {

std::vector<SettingSpec> readSpecs() {
    std::vector<SettingSpec> specs;
    const auto& fields = protocolDefinition().at("messages").at("client").at("settings").at("fields");
    for (const auto& [name, f] : fields.items()) {
        if (name == "seq") {
            continue;
        }
        SettingSpec s;
        s.name = name;
        s.type = f.at("type");
        s.doc = f.value("doc", "");
        s.defaultValue = f.value("default", nlohmann::json());
        s.hasRange = f.contains("min") && f.contains("max");
        s.min = f.value("min", 0.0);
        s.max = f.value("max", 0.0);
        s.nullable = f.value("nullable", false);
        s.fixedKnob = f.value("fixed_knob", false);
        s.target = f.value("target", false);
        if (f.contains("values")) {
            for (const auto& v : f.at("values")) {
                if (v.is_string()) {
                    s.names.push_back(v);
                } else {
                    s.allowedIntegers.push_back(v);
                }
            }
        }
        specs.push_back(std::move(s));
    }
    return specs;
}

}  // namespace

const std::vector<SettingSpec>& settingSpecs() {
    static const std::vector<SettingSpec> specs = readSpecs();
    return specs;
}

const SettingSpec& settingSpec(std::string_view name) {
    for (const auto& s : settingSpecs()) {
        if (s.name == name) {
            return s;
        }
    }
    throw std::out_of_range("messages.json settings define no field " + std::string(name));
}

bool clearsTargets(const std::function<bool(std::string_view)>& present) {
    bool knob = false;
    for (const auto& s : settingSpecs()) {
        if (present(s.name)) {
            if (s.target) {
                return false;
            }
            knob = knob || s.fixedKnob;
        }
    }
    return knob;
}

}  // namespace slabcast::proto
