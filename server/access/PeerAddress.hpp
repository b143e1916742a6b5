#pragma once
// The peer address an audit line names: the socket's, or behind a trusted proxy (--trust-proxy) the
// first hop of X-Forwarded-For (the client as the first proxy saw it; later hops were added by
// proxies). Pure functions, any thread.

#include <string>

namespace slabcast::access {

// The first comma-separated item of an X-Forwarded-For value, trimmed, when it looks like an address
// (IPv4, IPv6 or [IPv6]:port: hex digits, '.', ':', '[', ']', at most 64 characters); else "".
std::string firstForwardedHop(const std::string& forwardedFor);

// The address to record: the forwarded client when trusted and well formed, else the socket's.
std::string auditPeer(const std::string& socketPeer, const std::string& forwardedFor, bool trustProxy);

}  // namespace slabcast::access
