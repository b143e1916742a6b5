#pragma once
// Everything slabcast-server's command line configures about the network side. Plain data; the
// limits' defaults and ranges come from proto/messages.json "limits".

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "access/TokenTable.hpp"
#include "session/StreamSettings.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::net {

struct ServerConfig {
    std::string bindAddress = "127.0.0.1";
    int port = 8765;  // 0: any free port (the readiness line says which)
    // Empty: no token required (only allowed on loopback unless told otherwise); else each session
    // and /metrics must present one of them, and the session's identity is its name.
    access::TokenTable tokens;
    std::string tokenFile;    // where tokens came from, re-read on SIGHUP (empty: --token, or none)
    bool trustProxy = false;  // audit lines name X-Forwarded-For's first hop, not the socket's peer
    std::vector<std::string> allowedOrigins;  // empty: any Origin
    std::string tlsCertPath;
    std::string tlsKeyPath;
    std::string webRoot;  // empty: a built-in placeholder page at /

    // The limits, defaults from messages.json "limits"; limitFields() reads and writes them by name.
    int maxSessions = static_cast<int>(proto::limitSpec("max_sessions").defaultValue);
    std::size_t maxMessageBytes =
        static_cast<std::size_t>(proto::limitSpec("max_message_bytes").defaultValue);
    int64_t maxImagePixels = static_cast<int64_t>(proto::limitSpec("max_image_pixels").defaultValue);
    double maxCommandsPerS = proto::limitSpec("max_commands_per_s").defaultValue;
    double commandBurst = proto::limitSpec("command_burst").defaultValue;
    int idleFinalMs = static_cast<int>(proto::limitSpec("idle_final_ms").defaultValue);

    session::StreamSettings defaults = session::StreamSettings::serverDefaults();
    std::string serverVersion;
    // For hello: the measured steps interactive pairs are chosen from (session/QualityLadder.hpp
    // toJson) and the renderer's construction-time knobs ({filter, texture_precision}).
    nlohmann::json qualityLadder = nlohmann::json::array();
    nlohmann::json rendererOptions = nlohmann::json::object();
};

// One limit of ServerConfig by its messages.json name: the command line's options, their checks and
// hello's "limits" go through this table, so no list of names is written twice.
struct LimitField {
    std::string name;  // as in messages.json "limits"
    std::function<double(const ServerConfig&)> get;
    std::function<void(ServerConfig&, double)> set;
};
// Every limit of messages.json, in its order; throws std::logic_error when the two disagree.
const std::vector<LimitField>& limitFields();
// hello's "limits": each limit in force by name.
nlohmann::json limitsJson(const ServerConfig& config);

}  // namespace slabcast::net
