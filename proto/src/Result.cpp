#include "slabcast/proto/Result.hpp"

namespace slabcast::proto {

std::string_view errorCodeName(ErrorCode code) {
    switch (code) {
        case ErrorCode::BadJson:
            return "bad_json";
        case ErrorCode::BadMessage:
            return "bad_message";
        case ErrorCode::BadField:
            return "bad_field";
        case ErrorCode::OutOfRange:
            return "out_of_range";
        case ErrorCode::UnknownType:
            return "unknown_type";
        case ErrorCode::UnknownVolume:
            return "unknown_volume";
        case ErrorCode::TooLarge:
            return "too_large";
        case ErrorCode::RateLimited:
            return "rate_limited";
        case ErrorCode::Unauthorized:
            return "unauthorized";
        case ErrorCode::NotFound:
            return "not_found";
        case ErrorCode::IoError:
            return "io_error";
        case ErrorCode::CorruptData:
            return "corrupt_data";
        case ErrorCode::Unsupported:
            return "unsupported";
        case ErrorCode::BackendError:
            return "backend_error";
        case ErrorCode::Internal:
            return "internal";
    }
    return "internal";
}

}  // namespace slabcast::proto
