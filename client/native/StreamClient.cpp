#include "StreamClient.hpp"

#include <algorithm>
#include <cstring>

#include <libwebsockets.h>

#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::viewer {

using proto::ErrorCode;
using proto::makeError;

namespace {

// A pair larger than this is a broken or hostile server, not a picture: two 8192^2 16-bit eyes fit.
constexpr std::size_t MAX_MESSAGE_BYTES = std::size_t{300} << 20;

int trampoline(lws* wsi, lws_callback_reasons reason, void* user, void* in, size_t len) {
    (void)user;
    auto* client = static_cast<StreamClient*>(lws_context_user(lws_get_context(wsi)));
    return client ? client->callback(wsi, static_cast<int>(reason), in, len) : 0;
}

const lws_protocols CLIENT_PROTOCOLS[] = {
    {"slabcast", trampoline, 0, 65536, 0, nullptr, 0},
    {nullptr, nullptr, 0, 0, 0, nullptr, 0},
};

bool isTokenChar(char c) {
    // RFC 7230 tchar minus the ones a subprotocol list makes awkward.
    return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("!#$%&'*+-.^_`|~", c) != nullptr;
}

}  // namespace

// The reconnect timer: lws hands its callback the sul, so the sul comes first and the owner after it.
struct StreamClient::Timer {
    lws_sorted_usec_list_t sul;
    StreamClient* owner = nullptr;
};

proto::Result<ServerAddress> parseServerAddress(std::string_view url) {
    ServerAddress a;
    std::string_view rest = url;
    if (rest.rfind("ws://", 0) == 0) {
        rest.remove_prefix(5);
    } else if (rest.rfind("wss://", 0) == 0) {
        rest.remove_prefix(6);
        a.tls = true;
    } else {
        return makeError(
            ErrorCode::BadField,
            "server address must be ws://HOST:PORT or wss://HOST:PORT, got \"" + std::string(url) + "\"");
    }
    const auto slash = rest.find('/');
    std::string_view hostPort = rest.substr(0, slash);
    a.path = slash == std::string_view::npos ? proto::endpoint().path : std::string(rest.substr(slash));
    std::string_view portText;
    if (!hostPort.empty() && hostPort.front() == '[') {  // [::1]:port
        const auto close = hostPort.find(']');
        if (close == std::string_view::npos) {
            return makeError(ErrorCode::BadField,
                             "server address has an unclosed [: \"" + std::string(url) + "\"");
        }
        a.host = std::string(hostPort.substr(1, close - 1));
        if (close + 1 < hostPort.size() && hostPort[close + 1] == ':') {
            portText = hostPort.substr(close + 2);
        }
    } else {
        const auto colon = hostPort.rfind(':');
        a.host = std::string(hostPort.substr(0, colon));
        if (colon != std::string_view::npos) {
            portText = hostPort.substr(colon + 1);
        }
    }
    if (a.host.empty()) {
        return makeError(ErrorCode::BadField, "server address has no host: \"" + std::string(url) + "\"");
    }
    if (portText.empty()) {
        a.port = a.tls ? 443 : 80;
    } else {
        int port = 0;
        for (char c : portText) {
            if (c < '0' || c > '9' || port > 65535) {
                return makeError(ErrorCode::OutOfRange,
                                 "server port must be 1..65535, got \"" + std::string(portText) + "\"");
            }
            port = port * 10 + (c - '0');
        }
        if (port < 1 || port > 65535) {
            return makeError(ErrorCode::OutOfRange,
                             "server port must be 1..65535, got \"" + std::string(portText) + "\"");
        }
        a.port = port;
    }
    return a;
}

std::string pathWithVolume(const std::string& path, const std::string& volumeId) {
    static const char HEX[] = "0123456789ABCDEF";
    std::string encoded;
    for (const char ch : volumeId) {
        const auto u = static_cast<unsigned char>(ch);
        if (std::isalnum(u) || ch == '-' || ch == '_' || ch == '.' || ch == '~') {
            encoded += ch;
        } else {
            encoded += {'%', HEX[u >> 4], HEX[u & 15]};
        }
    }
    const char separator = path.find('?') == std::string::npos ? '?' : '&';
    return path + separator + proto::endpoint().volumeQueryParameter + "=" + encoded;
}

StreamClient::StreamClient(Options options)
    : mOptions(std::move(options)), mTimer(std::make_unique<Timer>()) {
    std::memset(&mTimer->sul, 0, sizeof mTimer->sul);
    mTimer->owner = this;
    mSubprotocols = proto::endpoint().subprotocol;
    if (!mOptions.token.empty()) {
        mSubprotocols += ", " + proto::endpoint().tokenSubprotocolPrefix + mOptions.token;
    }
}

StreamClient::~StreamClient() {
    {
        std::lock_guard lock(mMutex);
        mStop = true;
    }
    if (mContext) {
        lws_cancel_service(mContext);
    }
    if (mThread.joinable()) {
        mThread.join();
    }
    if (mContext) {
        lws_context_destroy(mContext);
    }
}

proto::Result<void> StreamClient::start(std::function<void()> notify) {
    if (!std::all_of(mOptions.token.begin(), mOptions.token.end(), isTokenChar)) {
        return makeError(
            ErrorCode::BadField,
            "--token may hold letters, digits and !#$%&'*+-.^_`|~ only (it travels in a header)");
    }
    mNotify = std::move(notify);
    lws_context_creation_info info;
    std::memset(&info, 0, sizeof info);
    info.port = CONTEXT_PORT_NO_LISTEN;
    info.protocols = CLIENT_PROTOCOLS;
    info.user = this;
    if (mOptions.address.tls) {
        info.options |= LWS_SERVER_OPTION_DO_SSL_GLOBAL_INIT;
    }
    mContext = lws_create_context(&info);
    if (!mContext) {
        return makeError(ErrorCode::Internal, "lws_create_context failed");
    }
    mThread = std::thread([this] {
        connectNow();
        serviceLoop();
    });
    return {};
}

void StreamClient::serviceLoop() {
    while (true) {
        {
            std::lock_guard lock(mMutex);
            if (mStop) {
                return;
            }
        }
        if (lws_service(mContext, 0) < 0) {
            return;
        }
    }
}

void StreamClient::connectNow() {
    lws_client_connect_info ci;
    std::memset(&ci, 0, sizeof ci);
    ci.context = mContext;
    ci.address = mOptions.address.host.c_str();
    ci.port = mOptions.address.port;
    ci.path = mOptions.address.path.c_str();
    ci.host = mOptions.address.host.c_str();
    ci.protocol = mSubprotocols.c_str();
    ci.local_protocol_name = "slabcast";
    ci.pwsi = &mWsi;
    if (mOptions.address.tls) {
        ci.ssl_connection = LCCSCF_USE_SSL;
        if (mOptions.allowSelfSigned) {
            ci.ssl_connection |= LCCSCF_ALLOW_SELFSIGNED | LCCSCF_SKIP_SERVER_CERT_HOSTNAME_CHECK;
        }
    }
    if (!lws_client_connect_via_info(&ci)) {
        mWsi = nullptr;
        scheduleReconnect("lws_client_connect_via_info failed for " + mOptions.address.host);
    }
}

void StreamClient::scheduleReconnect(const std::string& why) {
    {
        std::lock_guard lock(mMutex);
        mOpen = false;
        mOutbox.clear();
        if (mStop) {
            return;
        }
    }
    if (!mOptions.reconnect) {
        pushEvent({Event::Kind::Failed, why});
        return;
    }
    pushEvent({Event::Kind::Disconnected, why});
    lws_sul_schedule(
        mContext, 0, &mTimer->sul,
        [](lws_sorted_usec_list_t* sul) { reinterpret_cast<Timer*>(sul)->owner->onReconnectTimer(); },
        static_cast<lws_usec_t>(mBackoff.next().count()) * LWS_US_PER_MS);
}

void StreamClient::onReconnectTimer() {
    connectNow();
}

void StreamClient::pushEvent(Event event) {
    {
        std::lock_guard lock(mMutex);
        mEvents.push_back(std::move(event));
    }
    mActivity.notify_all();
    if (mNotify) {
        mNotify();
    }
}

void StreamClient::sendText(std::string text) {
    {
        std::lock_guard lock(mMutex);
        if (!mOpen) {
            return;
        }
        mOutbox.push_back(std::move(text));
    }
    lws_cancel_service(mContext);
}

std::vector<StreamClient::Event> StreamClient::takeEvents() {
    std::lock_guard lock(mMutex);
    std::vector<Event> events(std::make_move_iterator(mEvents.begin()),
                              std::make_move_iterator(mEvents.end()));
    mEvents.clear();
    return events;
}

std::optional<std::vector<uint8_t>> StreamClient::takeLatestPair() {
    std::lock_guard lock(mMutex);
    auto pair = std::move(mLatestPair);
    mLatestPair.reset();
    return pair;
}

bool StreamClient::waitForActivity(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mMutex);
    return mActivity.wait_for(lock, timeout, [&] { return !mEvents.empty() || mLatestPair.has_value(); });
}

uint64_t StreamClient::pairsReceived() const {
    std::lock_guard lock(mMutex);
    return mPairsReceived;
}

uint64_t StreamClient::pairsReplaced() const {
    std::lock_guard lock(mMutex);
    return mPairsReplaced;
}

std::chrono::milliseconds StreamClient::currentBackoff() const {
    return mBackoff.current();
}

int StreamClient::callback(lws* wsi, int reasonValue, void* in, std::size_t len) {
    const auto reason = static_cast<lws_callback_reasons>(reasonValue);
    switch (reason) {
        case LWS_CALLBACK_CLIENT_ESTABLISHED: {
            mBackoff.reset();
            {
                std::lock_guard lock(mMutex);
                mOpen = true;
            }
            pushEvent({Event::Kind::Connected, {}});
            return 0;
        }
        case LWS_CALLBACK_CLIENT_CONNECTION_ERROR: {
            mWsi = nullptr;
            std::string why = in && len ? std::string(static_cast<const char*>(in),
                                                      strnlen(static_cast<const char*>(in), len))
                                        : "connection error";
            // A refused handshake is an HTTP answer (proto/PROTOCOL.md): its status says why.
            if (const unsigned status = wsi ? lws_http_client_http_response(wsi) : 0; status > 0) {
                why += " (HTTP " + std::to_string(status) + ")";
            }
            scheduleReconnect(why);
            return 0;
        }
        case LWS_CALLBACK_CLIENT_CLOSED: {
            mWsi = nullptr;
            scheduleReconnect("the server closed the connection");
            return 0;
        }
        case LWS_CALLBACK_CLIENT_RECEIVE: {
            if (lws_is_first_fragment(wsi)) {
                mRx.clear();
            }
            if (mRx.size() + len > MAX_MESSAGE_BYTES) {
                return -1;  // closes; the reconnect starts afresh
            }
            const auto* p = static_cast<const unsigned char*>(in);
            mRx.insert(mRx.end(), p, p + len);
            if (!lws_is_final_fragment(wsi)) {
                return 0;
            }
            if (lws_frame_is_binary(wsi)) {
                {
                    std::lock_guard lock(mMutex);
                    mPairsReceived++;
                    if (mLatestPair) {
                        mPairsReplaced++;
                    }
                    mLatestPair.emplace(mRx.begin(), mRx.end());
                }
                mActivity.notify_all();
                if (mNotify) {
                    mNotify();
                }
            } else {
                pushEvent({Event::Kind::Text, std::string(mRx.begin(), mRx.end())});
            }
            mRx.clear();
            return 0;
        }
        case LWS_CALLBACK_CLIENT_WRITEABLE: {
            std::string text;
            bool more = false;
            {
                std::lock_guard lock(mMutex);
                if (mOutbox.empty()) {
                    return 0;
                }
                text = std::move(mOutbox.front());
                mOutbox.pop_front();
                more = !mOutbox.empty();
            }
            mWriteBuffer.resize(LWS_PRE + text.size());
            std::memcpy(mWriteBuffer.data() + LWS_PRE, text.data(), text.size());
            if (lws_write(wsi, mWriteBuffer.data() + LWS_PRE, text.size(), LWS_WRITE_TEXT) <
                static_cast<int>(text.size())) {
                return -1;
            }
            if (more) {
                lws_callback_on_writable(wsi);
            }
            return 0;
        }
        case LWS_CALLBACK_EVENT_WAIT_CANCELLED: {
            std::lock_guard lock(mMutex);
            if (mWsi && mOpen && !mOutbox.empty()) {
                lws_callback_on_writable(mWsi);
            }
            return 0;
        }
        default:
            return 0;
    }
}

}  // namespace slabcast::viewer
