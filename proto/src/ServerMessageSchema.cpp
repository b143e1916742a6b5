#include "slabcast/proto/ServerMessageSchema.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::proto {

using nlohmann::json;

namespace {

Error wrong(const std::string& path, const std::string& what) {
    return makeError(ErrorCode::BadMessage, path + ": " + what);
}

// "values" as a list, or as the path of the section that lists them ("encodings": the encodings'
// names; "view.mode", "renderer_options.filter": that field's values).
json allowedValues(const json& values) {
    if (!values.is_string()) {
        return values;
    }
    const json* node = &protocolDefinition();
    std::stringstream path(values.get<std::string>());
    for (std::string part; std::getline(path, part, '.');) {
        node = node->is_object() && node->contains(part) ? &node->at(part) : nullptr;
        if (!node) {
            return json::array();
        }
    }
    if (node->is_object()) {
        return node->value("values", json::array());
    }
    json names = json::array();
    for (const auto& item : *node) {
        names.push_back(item.is_object() ? item.value("name", json()) : item);
    }
    return names;
}

// The first key of `actual` that `declared` does not have: the reply has gained an undeclared field.
Result<void> noUndeclaredKey(const json& declared, const json& actual, const std::string& path) {
    for (const auto& [key, value] : actual.items()) {
        if (!declared.contains(key)) {
            return wrong(path + "." + key, "is not declared in messages.json");
        }
    }
    return {};
}

// The same keys at every depth as the default view's JSON (a full view, nothing more).
Result<void> sameKeys(const json& expected, const json& actual, const std::string& path) {
    if (!expected.is_object()) {
        return {};
    }
    if (!actual.is_object()) {
        return wrong(path, "must be an object");
    }
    for (const auto& [key, value] : expected.items()) {
        if (!actual.contains(key)) {
            return wrong(path + "." + key, "missing");
        }
        if (auto r = sameKeys(value, actual.at(key), path + "." + key); !r) {
            return r;
        }
    }
    return noUndeclaredKey(expected, actual, path);
}

Result<void> checkValue(const json& spec, const json& value, const std::string& path);

// An object's fields: "fields", and a client message's ("fields_from") but those in "omit", every
// one required there; or a map whose every value is "values" (type object without fields).
Result<void> checkObject(const json& spec, const json& value, const std::string& path) {
    if (!value.is_object()) {
        return wrong(path, "must be an object");
    }
    if (spec.contains("values") && !spec.contains("fields") && !spec.contains("fields_from")) {
        for (const auto& [key, v] : value.items()) {
            if (auto r = checkValue(spec.at("values"), v, path + "." + key); !r) {
                return r;
            }
        }
        return {};
    }
    json fields = json::object();
    if (spec.contains("fields_from")) {
        std::string pointer = "/" + spec.at("fields_from").get<std::string>();
        std::replace(pointer.begin(), pointer.end(), '.', '/');
        const json& source = protocolDefinition().at(json::json_pointer(pointer));
        const json omit = spec.value("omit", json::array());
        for (const auto& [key, field] : source.items()) {
            if (std::find(omit.begin(), omit.end(), key) == omit.end()) {
                fields[key] = field;
                fields[key]["required"] = true;
            }
        }
    }
    const json declared = spec.value("fields", json::object());
    for (const auto& [key, field] : declared.items()) {
        fields[key] = field;
    }
    for (const auto& [key, field] : fields.items()) {
        if (!value.contains(key)) {
            if (field.value("required", true)) {
                return wrong(path + "." + key, "missing");
            }
            continue;
        }
        if (auto r = checkValue(field, value.at(key), path + "." + key); !r) {
            return r;
        }
    }
    return noUndeclaredKey(fields, value, path);
}

Result<void> checkNumber(const json& spec, const json& value, const std::string& path, bool integer) {
    if (!value.is_number() ||
        (integer && !value.is_number_integer() && std::floor(value.get<double>()) != value.get<double>())) {
        return wrong(
            path, std::string("must be ") + (integer ? "an integer" : "a number") + ", got " + value.dump());
    }
    const double v = value.get<double>();
    if ((spec.contains("min") && v < spec.at("min").get<double>()) ||
        (spec.contains("max") && v > spec.at("max").get<double>())) {
        return wrong(path, "must be in [" + spec.value("min", json("-inf")).dump() + ", " +
                               spec.value("max", json("inf")).dump() + "], got " + value.dump());
    }
    return {};
}

Result<void> checkValue(const json& spec, const json& value, const std::string& path) {
    if (value.is_null()) {
        return spec.value("nullable", false) ? Result<void>{} : wrong(path, "must not be null");
    }
    const std::string type = spec.value("type", "");
    Result<void> typed{};
    if (type == "string" || type == "enum") {
        typed = value.is_string() ? Result<void>{} : wrong(path, "must be a string, got " + value.dump());
    } else if (type == "integer" || type == "number") {
        typed = checkNumber(spec, value, path, type == "integer");
    } else if (type == "boolean") {
        typed =
            value.is_boolean() ? Result<void>{} : wrong(path, "must be true or false, got " + value.dump());
    } else if (type == "object") {
        return checkObject(spec, value, path);
    } else if (type == "array") {
        if (!value.is_array()) {
            return wrong(path, "must be an array");
        }
        if (spec.contains("length") && value.size() != spec.at("length").get<std::size_t>()) {
            return wrong(path, "must have " + spec.at("length").dump() + " items, has " +
                                   std::to_string(value.size()));
        }
        for (std::size_t i = 0; i < value.size(); ++i) {
            if (auto r = checkValue(spec.at("items"), value[i], path + "[" + std::to_string(i) + "]"); !r) {
                return r;
            }
        }
        return {};
    } else if (type == "view") {
        if (auto r = sameKeys(viewToJson(View::defaults()), value, path); !r) {
            return r;
        }
        View view = View::defaults();
        if (auto r = applyViewPatch(view, value); !r) {
            return wrong(path, r.error().message);
        }
        return {};
    } else {
        return wrong(path, "messages.json gives it no known type (" + type + ")");
    }
    if (!typed) {
        return typed;
    }
    if (spec.contains("values")) {
        const json allowed = allowedValues(spec.at("values"));
        if (std::find(allowed.begin(), allowed.end(), value) == allowed.end()) {
            return wrong(path, "must be one of " + allowed.dump() + ", got " + value.dump());
        }
    }
    return {};
}

}  // namespace

Result<void> checkServerMessage(const json& message) {
    if (!message.is_object() || !message.contains("type") || !message.at("type").is_string()) {
        return wrong("message", "must be an object with a string type");
    }
    const std::string type = message.at("type");
    const json& server = protocolDefinition().at("messages").at("server");
    if (type == "doc" || !server.contains(type)) {
        return wrong(type, "is not a server message type of messages.json");
    }
    return checkObject(server.at(type), message, type);
}

}  // namespace slabcast::proto
