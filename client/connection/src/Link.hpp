#pragma once
// What the context's one callback (ClientContext.cpp) talks to: each connection made in a context is
// a Link, found through the wsi's opaque user data. Private to the library.
//
// Threads: the context's service thread. A Link detaches itself from its wsi when destroyed, so the
// context's destruction (which closes what is still open) calls nobody who is gone.

#include <cstddef>
#include <string>

#include "slabcast/proto/Result.hpp"

struct lws;

namespace slabcast::connection {

class ClientContext;

class Link {
  public:
    virtual ~Link();
    // One lws callback for this link's wsi; what it returns goes back to lws (less than 0 closes).
    virtual int onEvent(lws* wsi, int reason, void* in, std::size_t len) = 0;
    // From now on lws calls nobody for this wsi (the destructor does this too).
    void detach();

    lws* wsi = nullptr;  // set by lws when the connection is made, cleared when it goes
};

// What a connection asks for. A websocket when `method` is empty, else an HTTP request.
struct ConnectRequest {
    std::string host;
    int port = 0;
    std::string path;
    std::string origin;        // empty: none
    std::string subprotocols;  // websocket only
    std::string method;        // "GET": HTTP
    bool tls = false;
    bool allowSelfSigned = false;
};

// Starts the connection for `link` (lws writes its wsi into link.wsi). False, with `why`, when lws
// refused to start it; lws may have reported the failure to the link's CONNECTION_ERROR already
// (when it failed after making the wsi), so the link checks its own state before reporting it again.
bool connectLink(ClientContext& context, const ConnectRequest& request, Link& link, std::string* why);

}  // namespace slabcast::connection
