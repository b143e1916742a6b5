#pragma once
// Everything slabcast-server's command line configures about the network side. Plain data; the
// limits' defaults and ranges come from proto/messages.json "limits".

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "access/TokenTable.hpp"
#include "session/StreamSettings.hpp"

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

    int maxSessions = 32;
    std::size_t maxMessageBytes = 65536;
    int64_t maxImagePixels = 4194304;
    double maxCommandsPerS = 240;
    double commandBurst = 120;
    int idleFinalMs = 150;

    session::StreamSettings defaults;
    std::string serverVersion;
    // For hello: the measured steps interactive pairs are chosen from (session/QualityLadder.hpp
    // toJson) and the renderer's construction-time knobs ({filter, texture_precision}).
    nlohmann::json qualityLadder = nlohmann::json::array();
    nlohmann::json rendererOptions = nlohmann::json::object();
};

}  // namespace slabcast::net
