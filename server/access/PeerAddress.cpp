#include "access/PeerAddress.hpp"

#include <algorithm>

namespace slabcast::access {

std::string firstForwardedHop(const std::string& forwardedFor) {
    const std::string first = forwardedFor.substr(0, forwardedFor.find(','));
    const auto b = first.find_first_not_of(" \t");
    if (b == std::string::npos) {
        return {};
    }
    const auto e = first.find_last_not_of(" \t");
    std::string hop = first.substr(b, e - b + 1);
    // Anything else (a name, "unknown", a header a client forged with quotes or spaces) is not
    // written to the log: the caller falls back to the socket's address.
    const bool address = hop.size() <= 64 && std::all_of(hop.begin(), hop.end(), [](char c) {
                             return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') ||
                                    (c >= 'A' && c <= 'F') || c == '.' || c == ':' || c == '[' || c == ']';
                         });
    return address ? hop : std::string();
}

std::string auditPeer(const std::string& socketPeer, const std::string& forwardedFor, bool trustProxy) {
    if (trustProxy) {
        if (std::string hop = firstForwardedHop(forwardedFor); !hop.empty()) {
            return hop;
        }
    }
    return socketPeer;
}

}  // namespace slabcast::access
