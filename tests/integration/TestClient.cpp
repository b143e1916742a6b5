#include "TestClient.hpp"

#include <cstring>

#include <libwebsockets.h>

namespace slabcast::testing {

namespace {

int trampoline(lws* wsi, lws_callback_reasons reason, void* user, void* in, size_t len) {
    (void)user;
    auto* client = static_cast<TestClient*>(lws_context_user(lws_get_context(wsi)));
    return client ? client->callback(wsi, static_cast<int>(reason), in, len) : 0;
}

const lws_protocols CLIENT_PROTOCOLS[] = {
    {"slabcast", trampoline, 0, 65536, 0, nullptr, 0},
    {nullptr, nullptr, 0, 0, 0, nullptr, 0},
};

}  // namespace

std::unique_ptr<TestClient> TestClient::connect(int port, const Options& options, std::string* error,
                                                std::chrono::milliseconds timeout) {
    std::unique_ptr<TestClient> client(new TestClient());
    lws_set_log_level(LLL_ERR, nullptr);
    lws_context_creation_info info;
    std::memset(&info, 0, sizeof info);
    info.port = CONTEXT_PORT_NO_LISTEN;
    info.protocols = CLIENT_PROTOCOLS;
    info.user = client.get();
    if (options.tls) {
        info.options |= LWS_SERVER_OPTION_DO_SSL_GLOBAL_INIT;
    }
    client->mContext = lws_create_context(&info);
    if (!client->mContext) {
        if (error) {
            *error = "lws_create_context failed";
        }
        return nullptr;
    }
    lws_client_connect_info ci;
    std::memset(&ci, 0, sizeof ci);
    ci.context = client->mContext;
    ci.address = "127.0.0.1";
    ci.port = port;
    ci.path = options.path.c_str();
    ci.host = "127.0.0.1";
    ci.origin = options.origin.empty() ? nullptr : options.origin.c_str();
    ci.protocol = options.subprotocols.c_str();
    ci.local_protocol_name = "slabcast";
    ci.pwsi = &client->mWsi;
    if (options.tls) {
        ci.ssl_connection = LCCSCF_USE_SSL | LCCSCF_ALLOW_SELFSIGNED | LCCSCF_SKIP_SERVER_CERT_HOSTNAME_CHECK;
    }
    if (!lws_client_connect_via_info(&ci)) {
        if (error) {
            *error = "lws_client_connect_via_info failed";
        }
        lws_context_destroy(client->mContext);
        client->mContext = nullptr;
        return nullptr;
    }
    client->mThread = std::thread([c = client.get()] { c->serviceLoop(); });
    std::unique_lock lock(client->mMutex);
    const bool decided =
        client->mChanged.wait_for(lock, timeout, [&] { return client->mState != State::Connecting; });
    if (!decided || client->mState != State::Open) {
        if (error) {
            *error = decided ? client->mFailure : "timed out connecting";
        }
        lock.unlock();
        return nullptr;  // the destructor stops the thread
    }
    return client;
}

TestClient::~TestClient() {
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

void TestClient::serviceLoop() {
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

void TestClient::sendText(std::string text) {
    {
        std::lock_guard lock(mMutex);
        mOutbox.push_back({false, std::move(text), {}});
    }
    lws_cancel_service(mContext);
}

void TestClient::sendBinary(std::vector<uint8_t> data) {
    {
        std::lock_guard lock(mMutex);
        mOutbox.push_back({true, {}, std::move(data)});
    }
    lws_cancel_service(mContext);
}

void TestClient::setReading(bool reading) {
    {
        std::lock_guard lock(mMutex);
        mWantReading = reading;
    }
    lws_cancel_service(mContext);
}

bool TestClient::closed() const {
    std::lock_guard lock(mMutex);
    return mState == State::Closed || mState == State::Failed;
}

bool TestClient::waitClosed(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mMutex);
    return mChanged.wait_for(lock, timeout,
                             [&] { return mState == State::Closed || mState == State::Failed; });
}

int TestClient::closeStatus() const {
    std::lock_guard lock(mMutex);
    return mCloseStatus;
}

std::string TestClient::closeReason() const {
    std::lock_guard lock(mMutex);
    return mCloseReason;
}

bool TestClient::tornMessage() const {
    std::lock_guard lock(mMutex);
    return mTorn;
}

std::optional<TestClient::Message> TestClient::next(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mMutex);
    if (!mChanged.wait_for(lock, timeout, [&] { return !mInbox.empty() || mState == State::Closed; }) ||
        mInbox.empty()) {
        return std::nullopt;
    }
    Message m = std::move(mInbox.front());
    mInbox.pop_front();
    return m;
}

std::optional<nlohmann::json> TestClient::nextJson(std::chrono::milliseconds timeout, int* skippedPairs) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) {
            return std::nullopt;
        }
        auto m = next(left);
        if (!m) {
            return std::nullopt;
        }
        if (m->binary) {
            if (skippedPairs) {
                ++*skippedPairs;
            }
            continue;
        }
        try {
            return nlohmann::json::parse(m->text);
        } catch (const nlohmann::json::exception&) {
            return nlohmann::json{{"type", "unparsable"}, {"text", m->text}};
        }
    }
}

std::optional<TestClient::Message> TestClient::nextPair(std::chrono::milliseconds timeout,
                                                        std::vector<std::string>* texts) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) {
            return std::nullopt;
        }
        auto m = next(left);
        if (!m) {
            return std::nullopt;
        }
        if (m->binary) {
            return m;
        }
        if (texts) {
            texts->push_back(m->text);
        }
    }
}

int TestClient::callback(lws* wsi, int reasonValue, void* in, std::size_t len) {
    const auto reason = static_cast<lws_callback_reasons>(reasonValue);
    switch (reason) {
        case LWS_CALLBACK_CLIENT_ESTABLISHED: {
            std::lock_guard lock(mMutex);
            mState = State::Open;
            mChanged.notify_all();
            return 0;
        }
        case LWS_CALLBACK_CLIENT_CONNECTION_ERROR: {
            std::lock_guard lock(mMutex);
            mState = State::Failed;
            mFailure = in ? std::string(static_cast<const char*>(in), len) : "connection error";
            mChanged.notify_all();
            return 0;
        }
        case LWS_CALLBACK_WS_PEER_INITIATED_CLOSE: {
            // The close frame's payload: a 2-byte status, then the reason.
            const auto* p = static_cast<const unsigned char*>(in);
            std::lock_guard lock(mMutex);
            if (p && len >= 2) {
                mCloseStatus = (p[0] << 8) | p[1];
                mCloseReason.assign(reinterpret_cast<const char*>(p) + 2, len - 2);
            }
            return 0;
        }
        case LWS_CALLBACK_CLIENT_CLOSED: {
            std::lock_guard lock(mMutex);
            mTorn = mTorn || mInMessage;
            mState = State::Closed;
            mWsi = nullptr;
            mChanged.notify_all();
            return 0;
        }
        case LWS_CALLBACK_CLIENT_RECEIVE: {
            if (lws_is_first_fragment(wsi)) {
                mRx.clear();
            }
            const auto* p = static_cast<const unsigned char*>(in);
            mRx.insert(mRx.end(), p, p + len);
            mInMessage = !lws_is_final_fragment(wsi);
            if (lws_is_final_fragment(wsi)) {
                Message m;
                m.binary = lws_frame_is_binary(wsi) != 0;
                if (m.binary) {
                    m.data.assign(mRx.begin(), mRx.end());
                } else {
                    m.text.assign(mRx.begin(), mRx.end());
                }
                std::lock_guard lock(mMutex);
                mInbox.push_back(std::move(m));
                mChanged.notify_all();
            }
            return 0;
        }
        case LWS_CALLBACK_CLIENT_WRITEABLE: {
            Message m;
            bool more = false;
            {
                std::lock_guard lock(mMutex);
                if (mOutbox.empty()) {
                    return 0;
                }
                m = std::move(mOutbox.front());
                mOutbox.pop_front();
                more = !mOutbox.empty();
            }
            const std::size_t n = m.binary ? m.data.size() : m.text.size();
            mWriteBuffer.resize(LWS_PRE + n);
            std::memcpy(mWriteBuffer.data() + LWS_PRE,
                        m.binary ? static_cast<const void*>(m.data.data()) : m.text.data(), n);
            if (lws_write(wsi, mWriteBuffer.data() + LWS_PRE, n,
                          m.binary ? LWS_WRITE_BINARY : LWS_WRITE_TEXT) < static_cast<int>(n)) {
                return -1;
            }
            if (more) {
                lws_callback_on_writable(wsi);
            }
            return 0;
        }
        case LWS_CALLBACK_EVENT_WAIT_CANCELLED: {
            std::lock_guard lock(mMutex);
            if (mWsi && mState == State::Open) {
                if (!mOutbox.empty()) {
                    lws_callback_on_writable(mWsi);
                }
                if (mWantReading != mReading) {
                    mReading = mWantReading;
                    lws_rx_flow_control(mWsi, mReading ? 1 : 0);
                }
            }
            return 0;
        }
        default:
            return 0;
    }
}

}  // namespace slabcast::testing
