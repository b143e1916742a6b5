#include "slabcast/connection/ClientContext.hpp"

#include <cstring>
#include <exception>
#include <vector>

#include <libwebsockets.h>

#include "Link.hpp"

namespace slabcast::connection {

namespace {

// The one callback of every client context: the context's own wake, else the link of the wsi.
int callback(lws* wsi, lws_callback_reasons reason, void* /*user*/, void* in, size_t len) {
    try {
        if (reason == LWS_CALLBACK_EVENT_WAIT_CANCELLED) {
            if (auto* context = static_cast<ClientContext*>(lws_context_user(lws_get_context(wsi)))) {
                context->runPosted();
            }
            return 0;
        }
        auto* link = wsi ? static_cast<Link*>(lws_get_opaque_user_data(wsi)) : nullptr;
        return link ? link->onEvent(wsi, static_cast<int>(reason), in, len) : 0;
    } catch (const std::exception& e) {
        lwsl_err("slabcast client callback: %s\n", e.what());
        return -1;  // closes this connection; the service goes on
    } catch (...) {
        lwsl_err("slabcast client callback: unknown exception\n");
        return -1;
    }
}

// Websockets and HTTP requests alike bind to this one protocol (local_protocol_name).
constexpr const char* LOCAL_PROTOCOL = "slabcast";

const lws_protocols PROTOCOLS[] = {
    {LOCAL_PROTOCOL, callback, 0, 65536, 0, nullptr, 0},
    {nullptr, nullptr, 0, 0, 0, nullptr, 0},
};

}  // namespace

Link::~Link() {
    detach();
}

void Link::detach() {
    if (wsi) {
        lws_set_opaque_user_data(wsi, nullptr);
        wsi = nullptr;
    }
}

proto::Result<std::unique_ptr<ClientContext>> ClientContext::create(const Options& options) {
    std::unique_ptr<ClientContext> context(new ClientContext());
    lws_context_creation_info info;
    std::memset(&info, 0, sizeof info);
    info.port = CONTEXT_PORT_NO_LISTEN;
    info.protocols = PROTOCOLS;
    info.user = context.get();
    if (options.tls) {
        info.options |= LWS_SERVER_OPTION_DO_SSL_GLOBAL_INIT;
    }
    if (options.serviceBufferBytes > 0) {
        info.pt_serv_buf_size = static_cast<unsigned int>(options.serviceBufferBytes);
    }
    context->mContext = lws_create_context(&info);
    if (!context->mContext) {
        return proto::makeError(proto::ErrorCode::Internal, "lws_create_context failed");
    }
    return context;
}

ClientContext::~ClientContext() {
    if (mContext) {
        lws_context_destroy(mContext);
    }
}

int ClientContext::service() {
    return lws_service(mContext, 0);
}

void ClientContext::post(std::function<void()> task) {
    {
        std::lock_guard lock(mMutex);
        mPosted.push_back(std::move(task));
    }
    lws_cancel_service(mContext);
}

void ClientContext::wake() {
    lws_cancel_service(mContext);
}

void ClientContext::runPosted() {
    std::deque<std::function<void()>> tasks;
    {
        std::lock_guard lock(mMutex);
        tasks.swap(mPosted);
    }
    for (auto& task : tasks) {
        // One task's failure is its own: the others still run, and the service goes on.
        try {
            task();
        } catch (const std::exception& e) {
            lwsl_err("slabcast client task: %s\n", e.what());
        } catch (...) {
            lwsl_err("slabcast client task: unknown exception\n");
        }
    }
}

void ClientContext::logErrorsOnly(LogSink sink) {
    lws_set_log_level(LLL_ERR, sink);
}

bool connectLink(ClientContext& context, const ConnectRequest& request, Link& link, std::string* why) {
    lws_client_connect_info ci;
    std::memset(&ci, 0, sizeof ci);
    ci.context = context.raw();
    ci.address = request.host.c_str();
    ci.port = request.port;
    ci.path = request.path.c_str();
    ci.host = request.host.c_str();
    ci.origin = request.origin.empty() ? nullptr : request.origin.c_str();
    ci.local_protocol_name = LOCAL_PROTOCOL;
    if (request.method.empty()) {
        ci.protocol = request.subprotocols.c_str();
    } else {
        ci.method = request.method.c_str();
        ci.protocol = LOCAL_PROTOCOL;
    }
    if (request.tls) {
        ci.ssl_connection = LCCSCF_USE_SSL;
        if (request.allowSelfSigned) {
            ci.ssl_connection |= LCCSCF_ALLOW_SELFSIGNED | LCCSCF_SKIP_SERVER_CERT_HOSTNAME_CHECK;
        }
    }
    ci.opaque_user_data = &link;
    ci.pwsi = &link.wsi;
    if (!lws_client_connect_via_info(&ci)) {
        link.wsi = nullptr;
        if (why) {
            *why = "lws_client_connect_via_info failed for " + request.host;
        }
        return false;
    }
    return true;
}

}  // namespace slabcast::connection
