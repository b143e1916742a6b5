#include "ConnectionMessages.hpp"

#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::viewer {

std::string describeConnectionFailure(const std::string& lwsReason, const StreamClient::Options& options) {
    const auto& a = options.address;
    const std::string where =
        std::string(a.tls ? "wss://" : "ws://") + a.host + ":" + std::to_string(a.port) + a.path;
    auto has = [&](const char* s) { return lwsReason.find(s) != std::string::npos; };
    // The viewer named its volume in the URL and the server (or every server behind a router) does
    // not hold it: the catalogue comes only with hello, so say how to see it.
    const std::string volumeArg = proto::endpoint().volumeQueryParameter + "=";
    if (has("HTTP 404") && a.path.find(volumeArg) != std::string::npos) {
        return "the server at " + where + " does not hold volume " +
               a.path.substr(a.path.find(volumeArg) + volumeArg.size()) + " (" + lwsReason +
               "): leave out --volume to open the first volume of its catalogue";
    }
    // The server refuses a websocket in its handshake filter (token, origin, session limit) by closing
    // the socket before it answers, which lws reports as a failed read; a proxy may answer non-101.
    if (has("read failed") || has("101") || has("403") || has("401") || has("HS:") || has("upgrade")) {
        return "the server at " + where + " refused the connection (" + lwsReason + "): " +
               (options.token.empty() ? "it may require a token (--token)" : "the token may be wrong") +
               ", its session limit may be reached, or it does not serve slabcast at this path";
    }
    if (has("Unable to connect") || has("refused") || has("connect failed")) {
        return "nothing answers at " + where + " (" + lwsReason + "): is slabcast-server running there?";
    }
    if (has("ssl") || has("SSL") || has("tls") || has("certificate")) {
        return "TLS with " + where + " failed (" + lwsReason + ")";
    }
    return "connection to " + where + " failed: " + lwsReason;
}

}  // namespace slabcast::viewer
