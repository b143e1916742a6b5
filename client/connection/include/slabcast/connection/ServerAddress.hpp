#pragma once
// Where a client connects and how it says who it is: the server address from a ws:// or wss:// URL,
// the protocol's query arguments on the path, and the subprotocol list that carries a token
// (proto/PROTOCOL.md "Transport"). Pure functions; any thread.

#include <string>
#include <string_view>

#include "slabcast/proto/Result.hpp"

namespace slabcast::connection {

// ws://HOST:PORT[/PATH] or wss://...; the path defaults to the protocol's endpoint (/stream).
struct ServerAddress {
    std::string host;
    int port = 0;
    bool tls = false;
    std::string path;
};
proto::Result<ServerAddress> parseServerAddress(std::string_view url);

// The path with NAME=VALUE added to its query (the value percent-encoded; &NAME= when it has a query
// already).
std::string pathWithQuery(const std::string& path, const std::string& name, const std::string& value);
// The path with the protocol's ?volume=ID, so that a router in front of several servers can send the
// session to one that holds the volume before the websocket opens.
std::string pathWithVolume(const std::string& path, const std::string& volumeId);

// Whether a token can travel in a header: RFC 7230 tchar minus what a subprotocol list makes awkward.
bool isValidToken(std::string_view token);
// The Sec-WebSocket-Protocol list: the protocol's subprotocol, and slabcast.token.T when there is a
// token.
std::string subprotocolsWithToken(const std::string& token);

}  // namespace slabcast::connection
