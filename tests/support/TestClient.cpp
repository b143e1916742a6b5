#include "TestClient.hpp"

namespace slabcast::testing {

std::unique_ptr<TestClient> TestClient::connect(int port, const Options& options, std::string* error,
                                                std::chrono::milliseconds timeout) {
    std::unique_ptr<TestClient> client(new TestClient());
    TestClient* c = client.get();
    connection::ClientContext::logErrorsOnly();
    auto context = connection::ClientContext::create({.tls = options.tls});
    if (!context) {
        if (error) {
            *error = context.error().message;
        }
        return nullptr;
    }
    client->mContext = std::move(context.value());
    connection::WebSocketConnection::Options o;
    o.host = "127.0.0.1";
    o.port = port;
    o.path = options.path;
    o.subprotocols = options.subprotocols;
    o.origin = options.origin;
    o.tls = options.tls;
    o.allowSelfSigned = options.tls;
    connection::WebSocketConnection::Handler h;
    h.opened = [c] {
        std::lock_guard lock(c->mMutex);
        c->mState = State::Open;
        c->mChanged.notify_all();
    };
    auto deliver = [c](Message m) {
        std::lock_guard lock(c->mMutex);
        c->mInbox.push_back(std::move(m));
        c->mChanged.notify_all();
    };
    h.text = [deliver](std::string_view text) { deliver({false, std::string(text), {}}); };
    h.binary = [deliver](std::span<const uint8_t> data) {
        deliver({true, {}, std::vector<uint8_t>(data.begin(), data.end())});
    };
    h.lost = [c](const connection::WebSocketConnection::Loss& loss) {
        std::lock_guard lock(c->mMutex);
        if (loss.failedToConnect) {
            c->mState = State::Failed;
            c->mFailure = loss.why;
        } else {
            c->mState = State::Closed;
            c->mCloseStatus = loss.closeStatus;
            c->mCloseReason = loss.closeReason;
            c->mTorn = c->mTorn || loss.tornMessage;
        }
        c->mChanged.notify_all();
    };
    client->mConnection =
        std::make_unique<connection::WebSocketConnection>(*client->mContext, std::move(o), std::move(h));
    client->mConnection->open();  // before the service thread: this thread is the only one yet
    client->mThread = std::make_unique<connection::ServiceThread>(*client->mContext);
    client->mThread->start();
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
    if (mThread) {
        mThread->stop();
    }
    mConnection.reset();
}

void TestClient::post(std::function<void(connection::WebSocketConnection&)> work) {
    mContext->post([this, work = std::move(work)] { work(*mConnection); });
}

void TestClient::sendText(std::string text) {
    post([text = std::move(text)](connection::WebSocketConnection& c) mutable {
        c.sendText(std::move(text));
    });
}

void TestClient::sendBinary(std::vector<uint8_t> data) {
    post([data = std::move(data)](connection::WebSocketConnection& c) mutable {
        c.sendBinary(std::move(data));
    });
}

void TestClient::setReading(bool reading) {
    post([reading](connection::WebSocketConnection& c) { c.setReading(reading); });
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

std::optional<TestClient::Message> TestClient::nextOfKind(bool binary, std::chrono::milliseconds timeout,
                                                          const std::function<void(Message&)>& passed) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) {
            return std::nullopt;
        }
        auto m = next(left);
        if (!m || m->binary == binary) {
            return m;
        }
        passed(*m);
    }
}

std::optional<nlohmann::json> TestClient::nextJson(std::chrono::milliseconds timeout, int* skippedPairs) {
    auto m = nextOfKind(false, timeout, [&](Message&) {
        if (skippedPairs) {
            ++*skippedPairs;
        }
    });
    if (!m) {
        return std::nullopt;
    }
    try {
        return nlohmann::json::parse(m->text);
    } catch (const nlohmann::json::exception&) {
        return nlohmann::json{{"type", "unparsable"}, {"text", m->text}};
    }
}

std::optional<TestClient::Message> TestClient::nextPair(std::chrono::milliseconds timeout,
                                                        std::vector<std::string>* texts) {
    return nextOfKind(true, timeout, [&](Message& text) {
        if (texts) {
            texts->push_back(std::move(text.text));
        }
    });
}

}  // namespace slabcast::testing
