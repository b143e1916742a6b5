#pragma once
// Result<T>: a value or an Error, spelled like std::expected (GCC 12 has no C++23).
// Error codes are the closed list the wire protocol uses (proto/messages.json "error_codes").

#include <cassert>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace slabcast::proto {

enum class ErrorCode {
    BadJson,        // text that is not JSON
    BadMessage,     // JSON that is not a valid message (missing type, wrong shape)
    BadField,       // a field with the wrong type
    OutOfRange,     // a field outside its documented range
    UnknownType,    // a message type this protocol version does not define
    UnknownVolume,  // a volume id that is not in the catalogue
    TooLarge,       // a message, image or volume over a configured limit
    RateLimited,    // commands arriving faster than the configured rate
    Unauthorized,   // missing or wrong token, refused origin
    NotFound,       // a file or resource that does not exist
    IoError,        // a read or write that failed
    CorruptData,    // a file whose content is inconsistent or truncated
    Unsupported,    // valid input that slabcast does not handle (e.g. an oblique volume)
    BackendError,   // EGL, OSMesa or GL refused
    Internal,       // a bug: should never reach a client
};

std::string_view errorCodeName(ErrorCode code);

struct Error {
    ErrorCode code = ErrorCode::Internal;
    std::string message;
};

inline Error makeError(ErrorCode code, std::string message) {
    return Error{code, std::move(message)};
}

template <class T>
class [[nodiscard]] Result {
  public:
    Result(T value) : mState(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit like expected
    Result(Error error) : mState(std::in_place_index<1>, std::move(error)) {}  // NOLINT

    bool hasValue() const { return mState.index() == 0; }
    explicit operator bool() const { return hasValue(); }

    T& value() & {
        assert(hasValue());
        return std::get<0>(mState);
    }
    const T& value() const& {
        assert(hasValue());
        return std::get<0>(mState);
    }
    T&& value() && {
        assert(hasValue());
        return std::get<0>(std::move(mState));
    }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }

    const Error& error() const {
        assert(!hasValue());
        return std::get<1>(mState);
    }

  private:
    std::variant<T, Error> mState;
};

template <>
class [[nodiscard]] Result<void> {
  public:
    Result() = default;
    Result(Error error) : mError(std::move(error)), mFailed(true) {}  // NOLINT

    bool hasValue() const { return !mFailed; }
    explicit operator bool() const { return hasValue(); }
    const Error& error() const {
        assert(mFailed);
        return mError;
    }

  private:
    Error mError;
    bool mFailed = false;
};

}  // namespace slabcast::proto
