#include "StreamClient.hpp"

#include "slabcast/proto/ReconnectBackoff.hpp"

namespace slabcast::viewer {

using proto::ErrorCode;
using proto::makeError;

namespace {

// A pair larger than this is a broken or hostile server, not a picture: two 8192^2 16-bit eyes fit.
constexpr std::size_t MAX_MESSAGE_BYTES = std::size_t{300} << 20;

}  // namespace

StreamClient::StreamClient(Options options) : mOptions(std::move(options)) {}

StreamClient::~StreamClient() {
    if (mThread) {
        mThread->stop();
    }
    mConnection.reset();
}

proto::Result<void> StreamClient::start(std::function<void()> notify) {
    if (!connection::isValidToken(mOptions.token)) {
        return makeError(
            ErrorCode::BadField,
            "--token may hold letters, digits and !#$%&'*+-.^_`|~ only (it travels in a header)");
    }
    mNotify = std::move(notify);
    auto context = connection::ClientContext::create({.tls = mOptions.address.tls});
    if (!context) {
        return context.error();
    }
    mContext = std::move(context.value());
    mBackoff = proto::ReconnectBackoff::FIRST;

    connection::WebSocketConnection::Options o;
    o.host = mOptions.address.host;
    o.port = mOptions.address.port;
    o.path = mOptions.address.path;
    o.tls = mOptions.address.tls;
    o.allowSelfSigned = mOptions.allowSelfSigned;
    o.subprotocols = connection::subprotocolsWithToken(mOptions.token);
    o.maxMessageBytes = MAX_MESSAGE_BYTES;
    o.reconnect.attempts = mOptions.reconnect ? -1 : 0;
    connection::WebSocketConnection::Handler h;
    h.opened = [this] {
        {
            std::lock_guard lock(mMutex);
            mOpen = true;
            mBackoff = mConnection->currentBackoff();
        }
        pushEvent({Event::Kind::Connected, {}});
    };
    h.text = [this](std::string_view text) { pushEvent({Event::Kind::Text, std::string(text)}); };
    h.binary = [this](std::span<const uint8_t> message) {
        {
            std::lock_guard lock(mMutex);
            mPairsReceived++;
            if (mLatestPair) {
                mPairsReplaced++;
            }
            mLatestPair.emplace(message.begin(), message.end());
        }
        mActivity.notify_all();
        if (mNotify) {
            mNotify();
        }
    };
    h.lost = [this](const connection::WebSocketConnection::Loss& loss) { onLost(loss); };
    mConnection = std::make_unique<connection::WebSocketConnection>(*mContext, std::move(o), std::move(h));

    // The first attempt is made on the service thread, like every later one.
    mContext->post([this] { mConnection->open(); });
    mThread = std::make_unique<connection::ServiceThread>(*mContext);
    mThread->start();
    return {};
}

void StreamClient::onLost(const connection::WebSocketConnection::Loss& loss) {
    std::string why = "the server closed the connection";
    if (loss.failedToConnect) {
        why = loss.why;
        // A refused handshake is an HTTP answer (proto/PROTOCOL.md): its status says why.
        if (loss.httpStatus > 0) {
            why += " (HTTP " + std::to_string(loss.httpStatus) + ")";
        }
    }
    {
        std::lock_guard lock(mMutex);
        mOpen = false;
        mBackoff = mConnection->currentBackoff();
    }
    pushEvent({loss.retrying ? Event::Kind::Disconnected : Event::Kind::Failed, std::move(why)});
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
            return;  // the session restores its state on the next connection
        }
    }
    mContext->post([this, text = std::move(text)]() mutable { mConnection->sendText(std::move(text)); });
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
    std::lock_guard lock(mMutex);
    return mBackoff;
}

}  // namespace slabcast::viewer
