#include "slabcast/connection/HttpFetch.hpp"

#include <cstring>

#include <libwebsockets.h>

#include "Link.hpp"
#include "slabcast/connection/ClientContext.hpp"
#include "slabcast/connection/ClientTimer.hpp"

namespace slabcast::connection {

namespace {

class HttpLink final : public Link {
  public:
    explicit HttpLink(std::size_t maxBodyBytes) : mMaxBodyBytes(maxBodyBytes) {}

    int onEvent(lws* w, int reasonValue, void* in, std::size_t len) override {
        const auto reason = static_cast<lws_callback_reasons>(reasonValue);
        switch (reason) {
            case LWS_CALLBACK_CLIENT_CONNECTION_ERROR:
                failure = in && len ? std::string(static_cast<const char*>(in),
                                                  strnlen(static_cast<const char*>(in), len))
                                    : "connection error";
                wsi = nullptr;
                done = true;
                return 0;
            case LWS_CALLBACK_ESTABLISHED_CLIENT_HTTP:
                response.status = static_cast<int>(lws_http_client_http_response(w));
                return 0;
            case LWS_CALLBACK_RECEIVE_CLIENT_HTTP_READ:
                if (response.body.size() + len <= mMaxBodyBytes) {
                    response.body.append(static_cast<const char*>(in), len);
                }
                return 0;
            case LWS_CALLBACK_RECEIVE_CLIENT_HTTP: {
                // lws hands the body over in RECEIVE_CLIENT_HTTP_READ from inside this read.
                char buffer[LWS_PRE + 4096];
                char* p = buffer + LWS_PRE;
                int n = sizeof buffer - LWS_PRE;
                return lws_http_client_read(w, &p, &n) < 0 ? -1 : 0;
            }
            case LWS_CALLBACK_COMPLETED_CLIENT_HTTP:
                done = true;
                return 0;
            case LWS_CALLBACK_CLOSED_CLIENT_HTTP:
                wsi = nullptr;
                done = true;
                return 0;
            default:
                return lws_callback_http_dummy(w, reason, nullptr, in, len);
        }
    }

    HttpResponse response;
    std::string failure;
    bool done = false;

  private:
    std::size_t mMaxBodyBytes;
};

}  // namespace

proto::Result<HttpResponse> fetchHttp(const HttpRequest& request) {
    auto created = ClientContext::create({});
    if (!created) {
        return created.error();
    }
    std::unique_ptr<ClientContext> context = std::move(created.value());
    HttpLink link(request.maxBodyBytes);
    ConnectRequest connect;
    connect.host = request.host;
    connect.port = request.port;
    connect.path = request.path;
    connect.origin = request.origin;
    connect.method = "GET";
    std::string why;
    if (!connectLink(*context, connect, link, &why)) {
        if (link.failure.empty()) {  // else CONNECTION_ERROR has said more already
            link.failure = why;
        }
        link.done = true;
    }
    bool timedOut = false;
    {
        ClientTimer deadline(*context);
        deadline.start(request.timeout, [&] { timedOut = true; });
        while (!link.done && !timedOut) {
            if (context->service() < 0) {
                break;
            }
        }
    }
    // The context closes what is still open (a kept-alive connection): not through the link, which goes
    // with this function.
    link.detach();
    context.reset();
    if (!link.failure.empty()) {
        return proto::makeError(proto::ErrorCode::IoError, link.failure);
    }
    if (!link.done) {
        return proto::makeError(proto::ErrorCode::IoError,
                                "no answer in " + std::to_string(request.timeout.count() / 1000.0) + " s");
    }
    return std::move(link.response);
}

}  // namespace slabcast::connection
