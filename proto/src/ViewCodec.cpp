#include "slabcast/proto/ViewCodec.hpp"

#include <cmath>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "OneOfText.hpp"
#include "slabcast_proto_embedded.hpp"

namespace slabcast::proto {

using nlohmann::json;

namespace {

// How each schema path reaches into View. The schema says what is valid; this table only says where
// a value is stored. ViewCodecTest checks that both list exactly the same paths.
struct Binding {
    std::function<void(View&, const json&)> set;
    std::function<json(const View&)> get;
};

template <class T>
Binding member(T View::*outer) {
    return {[outer](View& v, const json& j) { v.*outer = j.get<T>(); },
            [outer](const View& v) { return json(v.*outer); }};
}

template <class Outer, class T>
Binding nested(Outer View::*outer, T Outer::*inner) {
    return {[outer, inner](View& v, const json& j) { (v.*outer).*inner = j.get<T>(); },
            [outer, inner](const View& v) { return json((v.*outer).*inner); }};
}

const std::map<std::string, Binding>& bindings() {
    static const std::map<std::string, Binding> table = {
        {"window.level", nested(&View::window, &View::Window::level)},
        {"window.width", nested(&View::window, &View::Window::width)},
        {"slab.center_mm", nested(&View::slab, &View::Slab::centerMm)},
        {"slab.thickness_mm",
         {[](View& v, const json& j) {
              v.slab.thicknessMm = j.is_null() ? std::nullopt : std::optional<double>(j.get<double>());
          },
          [](const View& v) { return v.slab.thicknessMm ? json(*v.slab.thicknessMm) : json(nullptr); }}},
        {"slab.samples_per_slice", nested(&View::slab, &View::Slab::samplesPerSlice)},
        {"rotation.x_deg", nested(&View::rotation, &View::Rotation::xDeg)},
        {"rotation.y_deg", nested(&View::rotation, &View::Rotation::yDeg)},
        {"mode",
         {[](View& v, const json& j) {
              const auto s = j.get<std::string>();
              v.mode = s == "minip"  ? ProjectionMode::MinIp
                       : s == "mean" ? ProjectionMode::Mean
                                     : ProjectionMode::Mip;
          },
          [](const View& v) { return json(std::string(projectionModeName(v.mode))); }}},
        {"depth_falloff_per_mm", member(&View::depthFalloffPerMm)},
        {"stereo.parallax_deg", nested(&View::stereo, &View::Stereo::parallaxDeg)},
        {"stereo.distance_mm", nested(&View::stereo, &View::Stereo::distanceMm)},
        {"zoom", member(&View::zoom)},
        {"pan_mm",
         {[](View& v, const json& j) {
              v.panMm = {j[0].get<double>(), j[1].get<double>()};
          },
          [](const View& v) {
              return json::array({v.panMm[0], v.panMm[1]});
          }}},
        {"image.width", nested(&View::image, &View::Image::width)},
        {"image.height", nested(&View::image, &View::Image::height)},
        {"image.bits", nested(&View::image, &View::Image::bits)},
    };
    return table;
}

struct Schema {
    std::vector<FieldSpec> fields;
    std::map<std::string, std::size_t> byPath;
    std::map<std::string, json> defaults;
    View defaultView;
};

void collect(const json& node, const std::string& prefix, Schema& schema) {
    for (const auto& [key, value] : node.items()) {
        const std::string path = prefix.empty() ? key : prefix + "." + key;
        if (value.contains("fields")) {
            collect(value.at("fields"), path, schema);
            continue;
        }
        FieldSpec spec;
        spec.path = path;
        spec.type = value.at("type").get<std::string>();
        spec.unit = value.value("unit", "");
        spec.doc = value.value("doc", "");
        spec.min = value.value("min", 0.0);
        spec.max = value.value("max", 0.0);
        spec.nullable = value.value("nullable", false);
        spec.length = value.value("length", 0);
        if (spec.type == "enum") {
            spec.names = value.at("values").get<std::vector<std::string>>();
        } else if (value.contains("values")) {
            spec.allowedIntegers = value.at("values").get<std::vector<int>>();
        }
        schema.defaults[path] = value.at("default");
        schema.byPath[path] = schema.fields.size();
        schema.fields.push_back(std::move(spec));
    }
}

const Schema& schema() {
    static const Schema instance = [] {
        Schema s;
        const json doc = json::parse(embedded::messages_json);
        collect(doc.at("view"), "", s);
        for (const auto& spec : s.fields) {
            const auto it = bindings().find(spec.path);
            if (it == bindings().end()) {
                throw std::logic_error("messages.json view field without a C++ binding: " + spec.path);
            }
            it->second.set(s.defaultView, s.defaults.at(spec.path));
        }
        return s;
    }();
    return instance;
}

std::string formatNumber(double v) {
    std::ostringstream out;
    out.precision(10);
    out << v;
    return out.str();
}

std::string rangeText(const FieldSpec& spec) {
    if (spec.type == "enum") {
        return detail::oneOfText(spec.names, detail::quoted);
    }
    if (!spec.allowedIntegers.empty()) {
        return detail::oneOfText(spec.allowedIntegers, [](int n) { return std::to_string(n); });
    }
    std::string s = (spec.type == "integer" ? "an integer in [" : "a number in [") + formatNumber(spec.min) +
                    ", " + formatNumber(spec.max) + "]";
    if (spec.unit.size()) {
        s += " " + spec.unit;
    }
    if (spec.type == "number_array") {
        s = "an array of " + std::to_string(spec.length) + " numbers, each " + s.substr(2);
    }
    if (spec.nullable) {
        s += " or null";
    }
    return s;
}

Error fieldError(ErrorCode code, const FieldSpec& spec, const json& value) {
    return makeError(code, "view." + spec.path + " must be " + rangeText(spec) + ", got " + value.dump());
}

// JSON numbers from nlohmann are finite (it refuses NaN and overflows at parse time), but a patch
// built in C++ may carry anything, so finiteness is checked here too.
bool numberInRange(const FieldSpec& spec, const json& v) {
    if (!v.is_number()) {
        return false;
    }
    const double d = v.get<double>();
    return std::isfinite(d) && d >= spec.min && d <= spec.max;
}

Result<void> checkValue(const FieldSpec& spec, const json& v) {
    if (spec.nullable && v.is_null()) {
        return {};
    }
    if (spec.type == "number") {
        if (!v.is_number()) {
            return fieldError(ErrorCode::BadField, spec, v);
        }
        if (!numberInRange(spec, v)) {
            return fieldError(ErrorCode::OutOfRange, spec, v);
        }
    } else if (spec.type == "integer") {
        const bool integral =
            v.is_number_integer() || (v.is_number_float() && std::isfinite(v.get<double>()) &&
                                      v.get<double>() == std::floor(v.get<double>()));
        if (!integral) {
            return fieldError(ErrorCode::BadField, spec, v);
        }
        const double d = v.get<double>();
        if (!spec.allowedIntegers.empty()) {
            bool ok = false;
            for (int n : spec.allowedIntegers) {
                ok = ok || d == n;
            }
            if (!ok) {
                return fieldError(ErrorCode::OutOfRange, spec, v);
            }
        } else if (!(d >= spec.min && d <= spec.max)) {
            return fieldError(ErrorCode::OutOfRange, spec, v);
        }
    } else if (spec.type == "enum") {
        if (!v.is_string()) {
            return fieldError(ErrorCode::BadField, spec, v);
        }
        bool ok = false;
        for (const auto& n : spec.names) {
            ok = ok || v.get<std::string>() == n;
        }
        if (!ok) {
            return fieldError(ErrorCode::OutOfRange, spec, v);
        }
    } else if (spec.type == "number_array") {
        if (!v.is_array() || static_cast<int>(v.size()) != spec.length) {
            return fieldError(ErrorCode::BadField, spec, v);
        }
        for (const auto& e : v) {
            if (!e.is_number()) {
                return fieldError(ErrorCode::BadField, spec, v);
            }
            if (!numberInRange(spec, e)) {
                return fieldError(ErrorCode::OutOfRange, spec, v);
            }
        }
    }
    return {};
}

// Walks the patch, checking every named field; collects the assignments so that nothing changes
// unless everything is valid.
Result<void> walk(const json& node, const std::string& prefix, std::vector<std::pair<std::string, json>>& out,
                  std::vector<std::string>* ignored) {
    const Schema& s = schema();
    for (const auto& [key, value] : node.items()) {
        const std::string path = prefix.empty() ? key : prefix + "." + key;
        const auto it = s.byPath.find(path);
        if (it != s.byPath.end()) {
            const FieldSpec& spec = s.fields[it->second];
            if (auto r = checkValue(spec, value); !r) {
                return r.error();
            }
            out.emplace_back(path, value);
            continue;
        }
        // Is it a group (e.g. "window")?
        bool isGroup = false;
        for (const auto& spec : s.fields) {
            if (spec.path.rfind(path + ".", 0) == 0) {
                isGroup = true;
                break;
            }
        }
        if (isGroup) {
            if (!value.is_object()) {
                return makeError(ErrorCode::BadField,
                                 "view." + path + " must be an object, got " + value.dump());
            }
            if (auto r = walk(value, path, out, ignored); !r) {
                return r;
            }
        } else if (ignored) {
            ignored->push_back("view." + path);
        }
    }
    return {};
}

}  // namespace

std::string_view projectionModeName(ProjectionMode mode) {
    switch (mode) {
        case ProjectionMode::Mip:
            return "mip";
        case ProjectionMode::MinIp:
            return "minip";
        case ProjectionMode::Mean:
            return "mean";
    }
    return "mip";
}

const View& View::defaults() {
    return schema().defaultView;
}

const std::vector<FieldSpec>& viewFieldSpecs() {
    return schema().fields;
}

Result<void> applyViewPatch(View& view, const json& patch, std::vector<std::string>* ignored) {
    if (!patch.is_object()) {
        return makeError(ErrorCode::BadField, "view must be a JSON object, got " + patch.dump());
    }
    std::vector<std::pair<std::string, json>> assignments;
    if (auto r = walk(patch, "", assignments, ignored); !r) {
        return r;
    }
    View updated = view;
    try {
        for (const auto& [path, value] : assignments) {
            bindings().at(path).set(updated, value);
        }
    } catch (const json::exception& e) {  // checkValue admitted something a binding cannot hold: a bug
        return makeError(ErrorCode::Internal, std::string("view codec: ") + e.what());
    }
    view = updated;
    return {};
}

Result<void> applyViewPatchText(View& view, const std::string& text, std::vector<std::string>* ignored) {
    json patch;
    try {
        patch = json::parse(text);
    } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1e400
        return makeError(ErrorCode::BadJson, std::string("view is not valid JSON: ") + e.what());
    }
    return applyViewPatch(view, patch, ignored);
}

json viewToJson(const View& view) {
    json out = json::object();
    for (const auto& spec : schema().fields) {
        out[json::json_pointer("/" + [&] {
            std::string p = spec.path;
            for (auto& c : p) {
                c = c == '.' ? '/' : c;
            }
            return p;
        }())] = bindings().at(spec.path).get(view);
    }
    return out;
}

}  // namespace slabcast::proto
