#include "slabcast/connection/WebSocketConnection.hpp"

#include <cstring>
#include <deque>

#include <libwebsockets.h>

#include "Link.hpp"
#include "slabcast/connection/ClientContext.hpp"
#include "slabcast/connection/ClientTimer.hpp"
#include "slabcast/connection/ServerAddress.hpp"
#include "slabcast/proto/ReconnectBackoff.hpp"

namespace slabcast::connection {

struct WebSocketConnection::Impl final : Link {
    struct Outgoing {
        bool binary = false;
        std::string bytes;
    };

    Impl(ClientContext& c, Options o, Handler h)
        : context(c), options(std::move(o)), handler(std::move(h)), reconnectTimer(c) {
        if (options.subprotocols.empty()) {
            options.subprotocols = subprotocolsWithToken("");
        }
        attemptsLeft = options.reconnect.attempts;
    }

    int onEvent(lws* wsi, int reason, void* in, std::size_t len) override;
    void connectNow();
    void handleLoss(Loss loss);
    void worked() {
        backoff.reset();
        attemptsLeft = options.reconnect.attempts;
    }
    void enqueue(Outgoing message) {
        if (!open) {
            return;
        }
        outbox.push_back(std::move(message));
        lws_callback_on_writable(wsi);
    }

    ClientContext& context;
    Options options;
    Handler handler;
    ClientTimer reconnectTimer;
    ConnectRequest request;  // of the attempt under way: kept while lws may read its strings
    proto::ReconnectBackoff backoff;
    int attemptsLeft = 0;
    bool connecting = false;  // an attempt is under way: its failure is still to be reported
    bool open = false;
    bool closing = false;  // close() was called
    bool reading = true;
    bool inMessage = false;  // fragments of a message have come, not its last one
    int closeStatus = 0;
    std::string closeReason;
    std::vector<uint8_t> rx;
    std::deque<Outgoing> outbox;
    std::vector<unsigned char> writeBuffer;
};

void WebSocketConnection::Impl::connectNow() {
    connecting = true;
    closeStatus = 0;
    closeReason.clear();
    request = ConnectRequest{};
    request.host = options.host;
    request.port = options.port;
    request.path = options.path;
    request.origin = options.origin;
    request.subprotocols = options.subprotocols;
    request.tls = options.tls;
    request.allowSelfSigned = options.allowSelfSigned;
    std::string why;
    // When lws fails after it made the wsi it has called CONNECTION_ERROR already (which reported
    // the loss); when it failed before, nothing has: report it here, once.
    if (!connectLink(context, request, *this, &why) && connecting) {
        Loss loss;
        loss.failedToConnect = true;
        loss.why = why;
        handleLoss(std::move(loss));
    }
}

void WebSocketConnection::Impl::handleLoss(Loss loss) {
    wsi = nullptr;
    connecting = false;
    open = false;
    outbox.clear();
    rx.clear();
    loss.tornMessage = inMessage;
    inMessage = false;
    loss.closeStatus = closeStatus;
    loss.closeReason = closeReason;
    loss.closedByUs = closing;
    const int attempts = options.reconnect.attempts;
    if (!closing && (attempts < 0 || attemptsLeft > 0)) {
        if (attempts > 0) {
            attemptsLeft--;
        }
        loss.retrying = true;
        loss.retryIn = backoff.next();
        reconnectTimer.start(loss.retryIn, [this] { connectNow(); });
    }
    if (handler.lost) {
        handler.lost(loss);
    }
}

int WebSocketConnection::Impl::onEvent(lws* w, int reasonValue, void* in, std::size_t len) {
    const auto reason = static_cast<lws_callback_reasons>(reasonValue);
    switch (reason) {
        case LWS_CALLBACK_CLIENT_ESTABLISHED: {
            connecting = false;
            open = true;
            if (options.reconnect.resetWhenOpened) {
                worked();
            }
            if (!reading) {
                lws_rx_flow_control(w, 0);
            }
            if (handler.opened) {
                handler.opened();
            }
            return 0;
        }
        case LWS_CALLBACK_CLIENT_CONNECTION_ERROR: {
            Loss loss;
            loss.failedToConnect = true;
            loss.why = in && len ? std::string(static_cast<const char*>(in),
                                               strnlen(static_cast<const char*>(in), len))
                                 : "connection error";
            // A refused handshake is an HTTP answer (proto/PROTOCOL.md): its status says why.
            loss.httpStatus = w ? lws_http_client_http_response(w) : 0;
            handleLoss(std::move(loss));
            return 0;
        }
        case LWS_CALLBACK_WS_PEER_INITIATED_CLOSE: {
            // The close frame's payload: a 2-byte status, then the reason.
            const auto* p = static_cast<const unsigned char*>(in);
            if (p && len >= 2) {
                closeStatus = (p[0] << 8) | p[1];
                closeReason.assign(reinterpret_cast<const char*>(p) + 2, len - 2);
            }
            return 0;
        }
        case LWS_CALLBACK_CLIENT_CLOSED: {
            handleLoss(Loss{});
            return 0;
        }
        case LWS_CALLBACK_CLIENT_RECEIVE: {
            if (lws_is_first_fragment(w)) {
                rx.clear();
            }
            if (options.maxMessageBytes > 0 && rx.size() + len > options.maxMessageBytes) {
                return -1;  // a broken or hostile server: close (a reconnection starts afresh)
            }
            const auto* p = static_cast<const uint8_t*>(in);
            rx.insert(rx.end(), p, p + len);
            inMessage = !lws_is_final_fragment(w);
            if (inMessage) {
                return 0;
            }
            if (lws_frame_is_binary(w)) {
                if (handler.binary) {
                    handler.binary(rx);
                }
            } else if (handler.text) {
                handler.text(std::string_view(reinterpret_cast<const char*>(rx.data()), rx.size()));
            }
            rx.clear();
            return 0;
        }
        case LWS_CALLBACK_CLIENT_WRITEABLE: {
            if (closing) {
                return -1;
            }
            if (outbox.empty()) {
                return 0;
            }
            const Outgoing message = std::move(outbox.front());
            outbox.pop_front();
            const std::size_t n = message.bytes.size();
            writeBuffer.resize(LWS_PRE + n);
            if (n > 0) {
                std::memcpy(writeBuffer.data() + LWS_PRE, message.bytes.data(), n);
            }
            if (lws_write(w, writeBuffer.data() + LWS_PRE, n,
                          message.binary ? LWS_WRITE_BINARY : LWS_WRITE_TEXT) < static_cast<int>(n)) {
                return -1;
            }
            if (!outbox.empty()) {
                lws_callback_on_writable(w);
            }
            return 0;
        }
        default:
            return 0;
    }
}

WebSocketConnection::WebSocketConnection(ClientContext& context, Options options, Handler handler)
    : mImpl(std::make_unique<Impl>(context, std::move(options), std::move(handler))) {}

WebSocketConnection::~WebSocketConnection() = default;

void WebSocketConnection::open() {
    if (mImpl->connecting || mImpl->open) {
        return;  // one attempt or websocket at a time
    }
    mImpl->closing = false;
    mImpl->reconnectTimer.cancel();
    mImpl->connectNow();
}

void WebSocketConnection::close() {
    mImpl->closing = true;
    mImpl->reconnectTimer.cancel();
    if (mImpl->wsi) {
        lws_callback_on_writable(mImpl->wsi);  // WRITEABLE while closing closes it
    }
}

void WebSocketConnection::sendText(std::string text) {
    mImpl->enqueue({false, std::move(text)});
}

void WebSocketConnection::sendBinary(std::vector<uint8_t> data) {
    mImpl->enqueue({true, std::string(data.begin(), data.end())});
}

void WebSocketConnection::setReading(bool reading) {
    if (reading == mImpl->reading) {
        return;
    }
    mImpl->reading = reading;
    if (mImpl->open && mImpl->wsi) {
        lws_rx_flow_control(mImpl->wsi, reading ? 1 : 0);
    }
}

void WebSocketConnection::setPath(std::string path) {
    mImpl->options.path = std::move(path);
}

void WebSocketConnection::connectionWorked() {
    mImpl->worked();
}

bool WebSocketConnection::isOpen() const {
    return mImpl->open;
}

std::chrono::milliseconds WebSocketConnection::currentBackoff() const {
    return mImpl->backoff.current();
}

}  // namespace slabcast::connection
