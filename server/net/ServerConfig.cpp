#include "net/ServerConfig.hpp"

#include <cmath>
#include <stdexcept>

namespace slabcast::net {

namespace {

template <class T>
LimitField field(const char* name, T ServerConfig::*member) {
    return {name, [member](const ServerConfig& c) { return static_cast<double>(c.*member); },
            [member](ServerConfig& c, double v) { c.*member = static_cast<T>(v); }};
}

}  // namespace

const std::vector<LimitField>& limitFields() {
    static const std::vector<LimitField> table = [] {
        // Where each limit goes; the names, their order, defaults and ranges are the schema's.
        const std::vector<LimitField> bound{field("max_sessions", &ServerConfig::maxSessions),
                                            field("max_message_bytes", &ServerConfig::maxMessageBytes),
                                            field("max_image_pixels", &ServerConfig::maxImagePixels),
                                            field("max_commands_per_s", &ServerConfig::maxCommandsPerS),
                                            field("command_burst", &ServerConfig::commandBurst),
                                            field("idle_final_ms", &ServerConfig::idleFinalMs)};
        std::vector<LimitField> ordered;
        for (const auto& spec : proto::limitSpecs()) {
            bool found = false;
            for (const auto& f : bound) {
                if (f.name == spec.name) {
                    ordered.push_back(f);
                    found = true;
                }
            }
            if (!found) {
                throw std::logic_error("net/ServerConfig.cpp has no field for the limit " + spec.name);
            }
        }
        if (ordered.size() != bound.size()) {
            throw std::logic_error("net/ServerConfig.cpp binds a limit messages.json does not define");
        }
        return ordered;
    }();
    return table;
}

nlohmann::json limitsJson(const ServerConfig& config) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& f : limitFields()) {
        const double v = f.get(config);
        // Whole numbers as JSON integers (max_sessions 32, not 32.0).
        out[f.name] = std::floor(v) == v && std::abs(v) < 9e15 ? nlohmann::json(static_cast<int64_t>(v))
                                                               : nlohmann::json(v);
    }
    return out;
}

}  // namespace slabcast::net
