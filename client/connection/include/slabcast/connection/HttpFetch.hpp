#pragma once
// A plain HTTP GET through libwebsockets' client, in a context of its own that the calling thread
// services until the answer is in or the timeout passes: slabcast-load reads the server's /metrics
// with it before and after a run. Any thread; blocks for at most `timeout`.

#include <chrono>
#include <cstddef>
#include <string>

#include "slabcast/proto/Result.hpp"

namespace slabcast::connection {

struct HttpRequest {
    std::string host = "127.0.0.1";
    int port = 80;
    std::string path = "/";
    std::string origin;  // empty: no Origin header
    std::chrono::milliseconds timeout{5000};
    std::size_t maxBodyBytes = std::size_t{16} << 20;  // what is read beyond it is dropped
};

struct HttpResponse {
    int status = 0;
    std::string body;
};

// Fails (IoError, lws's reason or "no answer in N s") when no answer came; any status is an answer.
proto::Result<HttpResponse> fetchHttp(const HttpRequest& request);

}  // namespace slabcast::connection
