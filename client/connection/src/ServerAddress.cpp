#include "slabcast/connection/ServerAddress.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>

#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::connection {

using proto::ErrorCode;
using proto::makeError;

proto::Result<ServerAddress> parseServerAddress(std::string_view url) {
    ServerAddress a;
    std::string_view rest = url;
    if (rest.rfind("ws://", 0) == 0) {
        rest.remove_prefix(5);
    } else if (rest.rfind("wss://", 0) == 0) {
        rest.remove_prefix(6);
        a.tls = true;
    } else {
        return makeError(
            ErrorCode::BadField,
            "server address must be ws://HOST:PORT or wss://HOST:PORT, got \"" + std::string(url) + "\"");
    }
    const auto slash = rest.find('/');
    std::string_view hostPort = rest.substr(0, slash);
    a.path = slash == std::string_view::npos ? proto::endpoint().path : std::string(rest.substr(slash));
    std::string_view portText;
    if (!hostPort.empty() && hostPort.front() == '[') {  // [::1]:port
        const auto close = hostPort.find(']');
        if (close == std::string_view::npos) {
            return makeError(ErrorCode::BadField,
                             "server address has an unclosed [: \"" + std::string(url) + "\"");
        }
        a.host = std::string(hostPort.substr(1, close - 1));
        if (close + 1 < hostPort.size() && hostPort[close + 1] == ':') {
            portText = hostPort.substr(close + 2);
        }
    } else {
        const auto colon = hostPort.rfind(':');
        a.host = std::string(hostPort.substr(0, colon));
        if (colon != std::string_view::npos) {
            portText = hostPort.substr(colon + 1);
        }
    }
    if (a.host.empty()) {
        return makeError(ErrorCode::BadField, "server address has no host: \"" + std::string(url) + "\"");
    }
    if (portText.empty()) {
        a.port = a.tls ? 443 : 80;
    } else {
        int port = 0;
        for (char c : portText) {
            if (c < '0' || c > '9' || port > 65535) {
                return makeError(ErrorCode::OutOfRange,
                                 "server port must be 1..65535, got \"" + std::string(portText) + "\"");
            }
            port = port * 10 + (c - '0');
        }
        if (port < 1 || port > 65535) {
            return makeError(ErrorCode::OutOfRange,
                             "server port must be 1..65535, got \"" + std::string(portText) + "\"");
        }
        a.port = port;
    }
    return a;
}

std::string pathWithQuery(const std::string& path, const std::string& name, const std::string& value) {
    static const char HEX[] = "0123456789ABCDEF";
    std::string encoded;
    for (const char ch : value) {
        const auto u = static_cast<unsigned char>(ch);
        if (std::isalnum(u) || ch == '-' || ch == '_' || ch == '.' || ch == '~') {
            encoded += ch;
        } else {
            encoded += {'%', HEX[u >> 4], HEX[u & 15]};
        }
    }
    const char separator = path.find('?') == std::string::npos ? '?' : '&';
    return path + separator + name + "=" + encoded;
}

std::string pathWithVolume(const std::string& path, const std::string& volumeId) {
    return pathWithQuery(path, proto::endpoint().volumeQueryParameter, volumeId);
}

bool isValidToken(std::string_view token) {
    return std::all_of(token.begin(), token.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("!#$%&'*+-.^_`|~", c) != nullptr;
    });
}

std::string subprotocolsWithToken(const std::string& token) {
    const proto::Endpoint& e = proto::endpoint();
    return token.empty() ? e.subprotocol : e.subprotocol + ", " + e.tokenSubprotocolPrefix + token;
}

}  // namespace slabcast::connection
