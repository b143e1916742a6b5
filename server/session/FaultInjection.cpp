#include "session/FaultInjection.hpp"

#include <charconv>

namespace slabcast::session {

namespace {

std::optional<uint64_t> positive(std::string_view text) {
    uint64_t value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || end != text.data() + text.size() || value == 0) {
        return std::nullopt;
    }
    return value;
}

proto::Error badItem(std::string_view item, const std::string& why) {
    return proto::makeError(proto::ErrorCode::OutOfRange, std::string(FaultInjection::ENVIRONMENT_VARIABLE) +
                                                              ": " + std::string(item) + ": " + why);
}

}  // namespace

proto::Result<std::shared_ptr<FaultInjection>> FaultInjection::parse(std::string_view spec) {
    auto faults = std::make_shared<FaultInjection>();
    while (!spec.empty()) {
        const std::size_t comma = spec.find(',');
        const std::string_view item = spec.substr(0, comma);
        spec = comma == std::string_view::npos ? std::string_view() : spec.substr(comma + 1);
        const std::size_t eq = item.find('=');
        const std::string_view name = item.substr(0, eq);
        std::string_view value = eq == std::string_view::npos ? std::string_view() : item.substr(eq + 1);
        if (name == "context_lost") {
            int times = 1;
            if (const std::size_t x = value.find('x'); x != std::string_view::npos) {
                const auto k = positive(value.substr(x + 1));
                if (!k || *k > 1000) {
                    return badItem(item, "xK must be a count in [1, 1000]");
                }
                times = static_cast<int>(*k);
                value = value.substr(0, x);
            }
            int worker = 0;
            if (const std::size_t at = value.find('@'); at != std::string_view::npos) {
                const std::string_view w = value.substr(at + 1);
                uint64_t parsed = 0;
                const auto [end, ec] = std::from_chars(w.data(), w.data() + w.size(), parsed);
                if (ec != std::errc() || end != w.data() + w.size() || parsed > 1024) {
                    return badItem(item, "@W must be a worker index");
                }
                worker = static_cast<int>(parsed);
                value = value.substr(0, at);
            }
            const auto n = positive(value);
            if (!n) {
                return badItem(item, "N must be a render count from 1");
            }
            faults->mContextLostAt = *n;
            faults->mContextLostWorker = worker;
            faults->mContextLossesLeft = times;
        } else if (name == "encode_failure") {
            const auto n = positive(value);
            if (!n) {
                return badItem(item, "N must be an encoding count from 1");
            }
            faults->mEncodeFailureAt = *n;
        } else {
            return badItem(item, "unknown fault (context_lost=N[@W][xK], encode_failure=N)");
        }
    }
    return faults;
}

std::string FaultInjection::describe() const {
    std::string out;
    if (mContextLostAt > 0) {
        out += "worker " + std::to_string(mContextLostWorker) + " loses its context at render " +
               std::to_string(mContextLostAt) + " (" + std::to_string(mContextLossesLeft) + " time(s))";
    }
    if (mEncodeFailureAt > 0) {
        out += (out.empty() ? "" : "; ") + std::string("encoding ") + std::to_string(mEncodeFailureAt) +
               " fails";
    }
    return out.empty() ? "none" : out;
}

std::optional<proto::Error> FaultInjection::beforeRender(int worker) {
    if (mContextLostAt == 0 || worker != mContextLostWorker) {
        return std::nullopt;
    }
    ++mRenders;
    const bool due = mContextLossesLeft > 0 && (mRenders == mContextLostAt || mArmedAfterRemake);
    if (due) {
        mLost = true;
        mArmedAfterRemake = false;
        --mContextLossesLeft;
    }
    if (!mLost) {
        return std::nullopt;
    }
    return proto::makeError(proto::ErrorCode::BackendError, "glReadPixels: GL_CONTEXT_LOST (injected by " +
                                                                std::string(ENVIRONMENT_VARIABLE) + ")");
}

void FaultInjection::rendererMade(int worker) {
    if (worker != mContextLostWorker || !mLost) {
        return;
    }
    mLost = false;
    mArmedAfterRemake = mContextLossesLeft > 0;
}

std::optional<proto::Error> FaultInjection::beforeEncode() {
    if (mEncodeFailureAt == 0 || ++mEncodes != mEncodeFailureAt) {
        return std::nullopt;
    }
    return proto::makeError(proto::ErrorCode::Internal, "ImageEncoder: encoder failed (injected by " +
                                                            std::string(ENVIRONMENT_VARIABLE) + ")");
}

bool isContextLost(const proto::Error& error) {
    return error.code == proto::ErrorCode::BackendError &&
           (error.message.find("GL_CONTEXT_LOST") != std::string::npos);
}

}  // namespace slabcast::session
