#include "MetricsScrape.hpp"

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include <libwebsockets.h>

namespace slabcast::load {

using proto::ErrorCode;
using proto::makeError;

std::map<std::string, double> parsePrometheusText(std::string_view text) {
    std::map<std::string, double> values;
    std::istringstream lines{std::string(text)};
    std::string line;
    while (std::getline(lines, line)) {
        if (line.empty() || line[0] == '#') {
            continue;
        }
        // name, optional {labels}, value (an optional timestamp after it is ignored).
        std::size_t nameEnd = line.find_first_of("{ ");
        if (nameEnd == std::string::npos || nameEnd == 0) {
            continue;
        }
        std::size_t valueStart = nameEnd;
        if (line[nameEnd] == '{') {
            // The closing brace outside any quoted label value (which may hold braces and \").
            bool quoted = false;
            valueStart = std::string::npos;
            for (std::size_t i = nameEnd + 1; i < line.size(); ++i) {
                if (quoted && line[i] == '\\') {
                    ++i;
                } else if (line[i] == '"') {
                    quoted = !quoted;
                } else if (!quoted && line[i] == '}') {
                    valueStart = i + 1;
                    break;
                }
            }
            if (valueStart == std::string::npos) {
                continue;
            }
        }
        const char* begin = line.c_str() + valueStart;
        char* end = nullptr;
        const double v = std::strtod(begin, &end);
        if (end == begin) {
            continue;
        }
        values[line.substr(0, nameEnd)] += v;
    }
    return values;
}

namespace {

struct Fetch {
    std::string body;
    int status = 0;
    bool done = false;
    std::string failure;
};

int httpCallback(lws* wsi, lws_callback_reasons reason, void* /*user*/, void* in, std::size_t len) {
    auto* f = static_cast<Fetch*>(lws_get_opaque_user_data(wsi));
    switch (reason) {
        case LWS_CALLBACK_CLIENT_CONNECTION_ERROR:
            if (f) {
                f->failure = in ? std::string(static_cast<const char*>(in), len) : "connection error";
                f->done = true;
            }
            return 0;
        case LWS_CALLBACK_ESTABLISHED_CLIENT_HTTP:
            if (f) {
                f->status = static_cast<int>(lws_http_client_http_response(wsi));
            }
            return 0;
        case LWS_CALLBACK_RECEIVE_CLIENT_HTTP_READ:
            if (f && f->body.size() + len <= (16u << 20)) {  // a metrics page is a few KiB
                f->body.append(static_cast<const char*>(in), len);
            }
            return 0;
        case LWS_CALLBACK_RECEIVE_CLIENT_HTTP: {
            char buffer[LWS_PRE + 4096];
            char* p = buffer + LWS_PRE;
            int n = sizeof buffer - LWS_PRE;
            return lws_http_client_read(wsi, &p, &n) < 0 ? -1 : 0;
        }
        case LWS_CALLBACK_COMPLETED_CLIENT_HTTP:
        case LWS_CALLBACK_CLOSED_CLIENT_HTTP:
            if (f) {
                f->done = true;
            }
            return 0;
        default:
            return lws_callback_http_dummy(wsi, reason, nullptr, in, len);
    }
}

const lws_protocols HTTP_PROTOCOLS[] = {
    {"slabcast-load-http", httpCallback, 0, 0, 0, nullptr, 0},
    {nullptr, nullptr, 0, 0, 0, nullptr, 0},
};

}  // namespace

proto::Result<std::map<std::string, double>> scrapeMetrics(const std::string& host, int port,
                                                           double timeoutS) {
    lws_set_log_level(LLL_ERR, nullptr);
    lws_context_creation_info info;
    std::memset(&info, 0, sizeof info);
    info.port = CONTEXT_PORT_NO_LISTEN;
    info.protocols = HTTP_PROTOCOLS;
    lws_context* context = lws_create_context(&info);
    if (!context) {
        return makeError(ErrorCode::Internal, "lws_create_context failed (metrics)");
    }
    Fetch fetch;
    lws_client_connect_info ci;
    std::memset(&ci, 0, sizeof ci);
    ci.context = context;
    ci.address = host.c_str();
    ci.port = port;
    ci.path = "/metrics";
    ci.host = host.c_str();
    ci.origin = host.c_str();
    ci.method = "GET";
    ci.protocol = HTTP_PROTOCOLS[0].name;
    ci.opaque_user_data = &fetch;
    if (!lws_client_connect_via_info(&ci)) {
        fetch.failure = "lws_client_connect_via_info failed";
        fetch.done = true;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeoutS);
    while (!fetch.done && std::chrono::steady_clock::now() < deadline) {
        if (lws_service(context, 50) < 0) {
            break;
        }
    }
    lws_context_destroy(context);
    const std::string where = "http://" + host + ":" + std::to_string(port) + "/metrics";
    if (!fetch.failure.empty()) {
        return makeError(ErrorCode::IoError, where + ": " + fetch.failure);
    }
    if (!fetch.done) {
        return makeError(ErrorCode::IoError, where + ": no answer in " + std::to_string(timeoutS) + " s");
    }
    if (fetch.status != 200) {
        return makeError(ErrorCode::IoError, where + ": HTTP status " + std::to_string(fetch.status));
    }
    return parsePrometheusText(fetch.body);
}

}  // namespace slabcast::load
