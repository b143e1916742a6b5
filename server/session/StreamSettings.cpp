#include "session/StreamSettings.hpp"

#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slabcast/proto/SettingsSchema.hpp"

namespace slabcast::session {

using nlohmann::json;

namespace {

// Where each field of the settings message goes: the schema says what is valid, this table only
// says which member holds it. Checked against the schema on first use (every field, no other).
struct Binding {
    const char* key;
    std::function<void(StreamSettings&, const json&)> set;
    std::function<json(const StreamSettings&)> get;
};

template <class T>
Binding plain(const char* key, T StreamSettings::*member) {
    return {key, [member](StreamSettings& s, const json& v) { s.*member = static_cast<T>(v.get<double>()); },
            [member](const StreamSettings& s) { return json(s.*member); }};
}

Binding flag(const char* key, bool StreamSettings::*member) {
    return {key, [member](StreamSettings& s, const json& v) { s.*member = v.get<bool>(); },
            [member](const StreamSettings& s) { return json(s.*member); }};
}

Binding encoding(const char* key, proto::Encoding StreamSettings::*member) {
    return {key,
            [member](StreamSettings& s, const json& v) {
                s.*member = proto::encodingFromName(v.get<std::string>()).value_or(s.*member);
            },
            [member](const StreamSettings& s) { return json(std::string(proto::encodingName(s.*member))); }};
}

Binding optionalEncoding(const char* key, std::optional<proto::Encoding> StreamSettings::*member) {
    return {key,
            [member](StreamSettings& s, const json& v) {
                s.*member = v.is_null() ? std::nullopt : proto::encodingFromName(v.get<std::string>());
            },
            [member](const StreamSettings& s) {
                return (s.*member) ? json(std::string(proto::encodingName(*(s.*member)))) : json();
            }};
}

Binding optional(const char* key, std::optional<double> StreamSettings::*member) {
    return {key,
            [member](StreamSettings& s, const json& v) {
                s.*member = v.is_null() ? std::nullopt : std::optional<double>(v.get<double>());
            },
            [member](const StreamSettings& s) { return (s.*member) ? json(*(s.*member)) : json(); }};
}

const std::vector<Binding>& bindings() {
    static const std::vector<Binding> table = [] {
        std::vector<Binding> t{encoding("encoding", &StreamSettings::finalEncoding),
                               encoding("interactive_encoding", &StreamSettings::interactiveEncoding),
                               optionalEncoding("slow_link_encoding", &StreamSettings::slowLinkEncoding),
                               plain("jpeg_quality", &StreamSettings::jpegQuality),
                               flag("interactive", &StreamSettings::interactive),
                               plain("interactive_scale", &StreamSettings::interactiveScale),
                               plain("interactive_plane_step", &StreamSettings::interactivePlaneStep),
                               plain("interactive_refine_counts", &StreamSettings::interactiveRefineCounts),
                               flag("interactive_slice_knots", &StreamSettings::interactiveSliceKnots),
                               flag("interactive_window_cull", &StreamSettings::interactiveWindowCull),
                               optional("interactive_target_ms", &StreamSettings::interactiveTargetMs),
                               optional("max_error_counts", &StreamSettings::maxErrorCounts)};
        std::set<std::string> bound;
        for (const auto& b : t) {
            bound.insert(b.key);
        }
        std::set<std::string> declared;
        for (const auto& spec : proto::settingSpecs()) {
            declared.insert(spec.name);
        }
        if (bound != declared) {
            throw std::logic_error(
                "session/StreamSettings.cpp binds other settings than messages.json declares");
        }
        return t;
    }();
    return table;
}

}  // namespace

proto::Encoding defaultEncoding(const char* name) {
    const auto e = proto::encodingFromName(proto::settingSpec(name).defaultValue.get<std::string>());
    if (!e) {
        throw std::logic_error(std::string("messages.json: the default of ") + name + " is no encoding");
    }
    return *e;
}

int defaultInteger(const char* name) {
    return proto::settingSpec(name).defaultValue.get<int>();
}

bool defaultBoolean(const char* name) {
    return proto::settingSpec(name).defaultValue.get<bool>();
}

StreamSettings StreamSettings::serverDefaults() {
    StreamSettings s;
    json all = json::object();
    for (const auto& spec : proto::settingSpecs()) {
        all[spec.name] = spec.defaultValue;
    }
    for (const auto& b : bindings()) {
        b.set(s, all.at(b.key));
    }
    return s;
}

void applySettings(StreamSettings& s, const json& m) {
    // A fixed interactive knob asked for without a target replaces the targets (the server's default
    // one included): the last thing the client asked for wins.
    if (proto::clearsTargets([&m](std::string_view key) { return m.contains(std::string(key)); })) {
        s.interactiveTargetMs.reset();
        s.maxErrorCounts.reset();
    }
    for (const auto& b : bindings()) {
        if (const auto it = m.find(b.key); it != m.end()) {
            b.set(s, *it);
        }
    }
}

json settingsToJson(const StreamSettings& s) {
    json out = json::object();
    for (const auto& b : bindings()) {
        out[b.key] = b.get(s);
    }
    return out;
}

}  // namespace slabcast::session
