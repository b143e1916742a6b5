#include "slabcast/proto/MessageCodec.hpp"

#include <cmath>
#include <map>
#include <vector>

#include "OneOfText.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::proto {

using nlohmann::json;

namespace {

struct MessageField {
    std::string name;
    std::string type;  // string | integer | number | boolean | object | enum
    bool required = false;
    bool nullable = false;  // null is accepted (and means "unset")
    double min = 0;
    double max = 0;
    bool hasRange = false;
    std::size_t maxLength = 0;  // string: 0 means unlimited
    std::vector<std::string> names;
    std::vector<double> allowed;
};

using MessageSchema = std::map<std::string, std::vector<MessageField>>;

const MessageSchema& clientSchema() {
    static const MessageSchema instance = [] {
        MessageSchema s;
        for (const auto& [type, spec] : protocolDefinition().at("messages").at("client").items()) {
            auto& fields = s[type];
            for (const auto& [name, f] : spec.at("fields").items()) {
                MessageField field;
                field.name = name;
                field.type = f.at("type");
                field.required = f.value("required", false);
                field.nullable = f.value("nullable", false);
                field.hasRange = f.contains("min");
                field.min = f.value("min", 0.0);
                field.max = f.value("max", 0.0);
                field.maxLength = f.value("max_length", std::size_t{0});
                if (field.type == "enum") {
                    field.names = f.at("values").get<std::vector<std::string>>();
                } else if (f.contains("values")) {
                    field.allowed = f.at("values").get<std::vector<double>>();
                }
                fields.push_back(std::move(field));
            }
        }
        return s;
    }();
    return instance;
}

std::string number(double v) {
    json j = v;
    if (v == std::floor(v) && std::fabs(v) < 1e15) {
        j = static_cast<int64_t>(v);
    }
    return j.dump();
}

std::string describe(const MessageField& f) {
    if (f.type == "enum") {
        return detail::oneOfText(f.names, detail::quoted);
    }
    if (!f.allowed.empty()) {
        return detail::oneOfText(f.allowed, number);
    }
    if (f.type == "integer" || f.type == "number") {
        std::string s = f.type == "integer" ? "an integer" : "a number";
        if (f.hasRange) {
            s += " in [" + number(f.min) + ", " + number(f.max) + "]";
        }
        return s;
    }
    if (f.type == "string" && f.maxLength > 0) {
        return "a string of at most " + std::to_string(f.maxLength) + " bytes";
    }
    return f.type == "object" ? "an object" : "a " + f.type;
}

Error fieldError(ErrorCode code, const std::string& type, const MessageField& f, const json& v) {
    std::string got = v.dump(-1, ' ', false, json::error_handler_t::replace);
    if (got.size() > 80) {
        got = got.substr(0, 77) + "...";
    }
    return makeError(code, type + "." + f.name + " must be " + describe(f) + ", got " + got);
}

bool isIntegral(const json& v) {
    if (v.is_number_integer()) {
        return true;
    }
    return v.is_number_float() && std::isfinite(v.get<double>()) &&
           v.get<double>() == std::floor(v.get<double>());
}

Result<void> checkField(const std::string& type, const MessageField& f, const json& v) {
    if (f.nullable && v.is_null()) {
        return {};
    }
    if (f.type == "string" || f.type == "enum") {
        if (!v.is_string()) {
            return fieldError(ErrorCode::BadField, type, f, v);
        }
        const auto& s = v.get_ref<const std::string&>();
        if (f.type == "enum") {
            for (const auto& n : f.names) {
                if (n == s) {
                    return {};
                }
            }
            return fieldError(ErrorCode::OutOfRange, type, f, v);
        }
        if (f.maxLength > 0 && s.size() > f.maxLength) {
            return fieldError(ErrorCode::OutOfRange, type, f, v);
        }
        return {};
    }
    if (f.type == "boolean") {
        return v.is_boolean() ? Result<void>{} : Result<void>{fieldError(ErrorCode::BadField, type, f, v)};
    }
    if (f.type == "object") {
        return v.is_object() ? Result<void>{} : Result<void>{fieldError(ErrorCode::BadField, type, f, v)};
    }
    // integer | number
    if (!v.is_number() || (f.type == "integer" && !isIntegral(v))) {
        return fieldError(ErrorCode::BadField, type, f, v);
    }
    const double d = v.get<double>();
    if (!f.allowed.empty()) {
        for (double a : f.allowed) {
            if (a == d) {
                return {};
            }
        }
        return fieldError(ErrorCode::OutOfRange, type, f, v);
    }
    if (f.hasRange && !(d >= f.min && d <= f.max)) {
        return fieldError(ErrorCode::OutOfRange, type, f, v);
    }
    return {};
}

// Deepest array/object nesting in JSON text, outside strings (messages.json max_json_depth). No
// message needs more than a few levels; refusing deep text before parsing keeps every later
// recursion (error messages dump the value they name) shallow, whatever the message size limit is.

bool tooDeep(std::string_view text) {
    int depth = 0;
    bool inString = false;
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (inString) {
            if (c == '\\') {
                ++i;
            } else if (c == '"') {
                inString = false;
            }
        } else if (c == '"') {
            inString = true;
        } else if (c == '[' || c == '{') {
            if (++depth > maxJsonDepth()) {
                return true;
            }
        } else if (c == ']' || c == '}') {
            --depth;
        }
    }
    return false;
}

}  // namespace

Result<ClientMessage> parseClientMessage(std::string_view text, std::optional<uint32_t>& seq) {
    seq.reset();
    if (tooDeep(text)) {
        return makeError(ErrorCode::BadMessage, "a message may nest arrays and objects at most " +
                                                    std::to_string(maxJsonDepth()) + " deep");
    }
    json doc;
    try {
        doc = json::parse(text.begin(), text.end());
    } catch (const json::exception& e) {
        return makeError(ErrorCode::BadJson, std::string("message is not valid JSON: ") + e.what());
    }
    if (!doc.is_object()) {
        return makeError(ErrorCode::BadMessage, "a message must be a JSON object with a string \"type\"");
    }
    // seq first, so that any later error can carry it.
    if (const auto it = doc.find("seq"); it != doc.end() && isIntegral(*it)) {
        const double d = it->get<double>();
        if (d >= 0 && d <= 4294967295.0) {
            seq = static_cast<uint32_t>(d);
        }
    }
    const auto typeIt = doc.find("type");
    if (typeIt == doc.end() || !typeIt->is_string()) {
        return makeError(ErrorCode::BadMessage, "a message must be a JSON object with a string \"type\"");
    }
    const std::string type = *typeIt;
    const auto& schema = clientSchema();
    const auto specIt = schema.find(type);
    if (specIt == schema.end()) {
        std::string known;
        for (const auto& [name, fields] : schema) {
            known += (known.empty() ? "" : ", ") + name;
        }
        std::string shown = typeIt->dump(-1, ' ', false, json::error_handler_t::replace);
        if (shown.size() > 66) {
            shown = shown.substr(0, 63) + "...";
        }
        return makeError(ErrorCode::UnknownType, "type must be one of " + known + ", got " + shown);
    }
    for (const auto& field : specIt->second) {
        const auto it = doc.find(field.name);
        if (it == doc.end()) {
            if (field.required) {
                return makeError(ErrorCode::BadMessage,
                                 type + "." + field.name + " is required (" + describe(field) + ")");
            }
            continue;
        }
        if (auto r = checkField(type, field, *it); !r) {
            return r.error();
        }
    }
    ClientMessage m;
    m.type = type;
    m.body = std::move(doc);
    m.seq = seq;
    return m;
}

Result<void> applyViewCommand(View& view, const ClientMessage& message) {
    View updated = view;
    // Only "view" defines preset; in any other message it is an unknown field, ignored.
    if (const auto it = message.body.find("preset"); message.type == "view" && it != message.body.end()) {
        const auto preset = findWindowPreset(it->get<std::string>());
        if (!preset) {
            std::string names;
            for (const auto& p : windowPresets()) {
                names += " \"" + p.name + "\"";
            }
            return makeError(ErrorCode::OutOfRange,
                             "view.preset must be one of" + names + ", got " + it->dump());
        }
        if (auto r = applyViewPatch(updated, presetViewPatch(*preset)); !r) {
            return r;
        }
    }
    if (const auto it = message.body.find("view"); it != message.body.end()) {
        if (auto r = applyViewPatch(updated, *it); !r) {
            return r;
        }
    }
    view = updated;
    return {};
}

json errorMessage(const Error& error, std::optional<uint32_t> seq) {
    json j = {
        {"type", "error"}, {"code", std::string(errorCodeName(error.code))}, {"message", error.message}};
    if (seq) {
        j["seq"] = *seq;
    }
    return j;
}

}  // namespace slabcast::proto
