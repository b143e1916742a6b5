#include "volume/DicomReaderWire.hpp"

#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace slabcast::volume {

namespace {

using proto::ErrorCode;
using proto::makeError;

static_assert(std::endian::native == std::endian::little, "the reply is little-endian on both ends");

constexpr std::size_t HEADER_BYTES = 5;
// dims, spacing, origin and the name's length.
constexpr std::size_t VOLUME_FIXED_BYTES = 3 * 4 + 6 * 8 + 4;

template <class T>
void put(std::string& out, T value) {
    char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    out.append(bytes, sizeof(T));
}

template <class T>
T take(std::string_view& in) {
    T value;
    std::memcpy(&value, in.data(), sizeof(T));
    in.remove_prefix(sizeof(T));
    return value;
}

std::string typeName(char type) {
    if (type >= 0x20 && type < 0x7f) {
        return std::string("'") + type + "'";
    }
    return "0x" + std::to_string(static_cast<unsigned char>(type));
}

}  // namespace

void DicomReplyWriter::writeAll(const void* data, std::size_t bytes) const {
    const char* p = static_cast<const char*>(data);
    while (bytes > 0) {
        const ssize_t n = ::write(mFd, p, bytes);
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n <= 0) {
            return;
        }
        p += n;
        bytes -= static_cast<std::size_t>(n);
    }
}

void DicomReplyWriter::record(char type, std::string_view payload) const {
    if (payload.size() > DicomReaderLimits::MAX_RECORD_BYTES) {
        payload = payload.substr(0, DicomReaderLimits::MAX_RECORD_BYTES);
    }
    std::string out;
    out.reserve(HEADER_BYTES + payload.size());
    out.push_back(type);
    put(out, static_cast<uint32_t>(payload.size()));
    out.append(payload);
    writeAll(out.data(), out.size());
}

void DicomReplyWriter::file(const std::string& path) const {
    record('F', path);
}

void DicomReplyWriter::progress(double fraction, const std::string& what) const {
    std::string payload;
    put(payload, fraction);
    payload += what;
    record('P', payload);
}

void DicomReplyWriter::warning(const std::string& message) const {
    record('W', message);
}

void DicomReplyWriter::error(const proto::Error& error) const {
    std::string payload(1, static_cast<char>(error.code));
    payload += error.message;
    record('E', payload);
}

void DicomReplyWriter::volume(const Volume& volume) const {
    std::string payload;
    for (int a = 0; a < 3; ++a) {
        put(payload, static_cast<int32_t>(volume.dims[a]));
    }
    for (int a = 0; a < 3; ++a) {
        put(payload, volume.spacingMm[a]);
    }
    for (int a = 0; a < 3; ++a) {
        put(payload, volume.originLpsMm[a]);
    }
    put(payload, static_cast<uint32_t>(volume.name.size()));
    payload += volume.name;
    payload += volume.modality;
    record('V', payload);
    writeAll(volume.hu.data(), volume.hu.size() * sizeof(int16_t));
}

bool DicomReplyParser::fail(std::string problem) {
    if (mProblem.empty()) {
        mProblem = std::move(problem);
    }
    return false;
}

bool DicomReplyParser::feed(const uint8_t* data, std::size_t bytes) {
    const char* p = reinterpret_cast<const char*>(data);
    while (bytes > 0) {
        if (failed()) {
            return false;
        }
        switch (mState) {
            case State::Header: {
                const std::size_t n = std::min(bytes, HEADER_BYTES - mPending.size());
                mPending.append(p, n);
                p += n;
                bytes -= n;
                if (mPending.size() == HEADER_BYTES) {
                    std::string_view h(mPending);
                    mType = take<char>(h);
                    mLength = take<uint32_t>(h);
                    mPending.clear();
                    if (mLength > DicomReaderLimits::MAX_RECORD_BYTES) {
                        return fail("record " + typeName(mType) + " of " + std::to_string(mLength) +
                                    " bytes is over the limit of " +
                                    std::to_string(DicomReaderLimits::MAX_RECORD_BYTES));
                    }
                    mState = State::Payload;
                    if (mLength == 0 && !takeRecord()) {
                        return false;
                    }
                }
                break;
            }
            case State::Payload: {
                const std::size_t n = std::min(bytes, mLength - mPending.size());
                mPending.append(p, n);
                p += n;
                bytes -= n;
                if (mPending.size() == mLength && !takeRecord()) {
                    return false;
                }
                break;
            }
            case State::Voxels: {
                const std::size_t total = mVoxelCount * sizeof(int16_t);
                const std::size_t n = std::min(bytes, total - mVoxelBytesDone);
                appendVoxelBytes(p, n);
                p += n;
                bytes -= n;
                if (mVoxelBytesDone == total) {
                    mState = State::Done;
                }
                break;
            }
            case State::Done:
                return fail(std::to_string(bytes) + " bytes after the end of the reply");
        }
    }
    return !failed();
}

// Grows the volume by the whole voxels in these bytes (amortised, as a vector grows), so memory
// follows what the child has sent, not what it claimed.
void DicomReplyParser::appendVoxelBytes(const char* data, std::size_t bytes) {
    std::vector<int16_t>& hu = mVolume->hu;
    std::size_t done = mVoxelBytesDone;
    if (done % 2 == 1 && bytes > 0) {
        const char pair[2] = {mOddByte, data[0]};
        int16_t v;
        std::memcpy(&v, pair, 2);
        hu.push_back(v);
        ++data;
        --bytes;
        ++done;
    }
    const std::size_t whole = bytes / 2;
    const std::size_t at = hu.size();
    hu.resize(at + whole);
    std::memcpy(reinterpret_cast<char*>(hu.data() + at), data, whole * 2);
    if (bytes % 2 == 1) {
        mOddByte = data[bytes - 1];
    }
    mVoxelBytesDone = done + bytes;
}

// Called with mPending holding the whole payload of a record of type mType.
bool DicomReplyParser::takeRecord() {
    std::string payload;
    payload.swap(mPending);
    mState = State::Header;
    switch (mType) {
        case 'F':
            mLastFile = payload;
            return true;
        case 'W':
            if (onWarning) {
                onWarning(payload);
            }
            return true;
        case 'P': {
            if (payload.size() < sizeof(double)) {
                return fail("progress record of " + std::to_string(payload.size()) + " bytes");
            }
            std::string_view in(payload);
            const double fraction = take<double>(in);
            if (!(fraction >= 0.0 && fraction <= 1.0)) {
                return fail("progress fraction out of [0, 1]");
            }
            if (onProgress) {
                onProgress(fraction, std::string(in));
            }
            return true;
        }
        case 'E': {
            const int code = payload.empty() ? -1 : static_cast<unsigned char>(payload.front());
            if (code < 0 || code > static_cast<int>(ErrorCode::Internal)) {
                return fail("error record without a valid error code");
            }
            mError =
                std::make_unique<proto::Error>(makeError(static_cast<ErrorCode>(code), payload.substr(1)));
            mState = State::Done;
            return true;
        }
        case 'V':
            return takeVolume(payload);
        default:
            return fail("unknown record type " + typeName(mType));
    }
}

bool DicomReplyParser::takeVolume(std::string_view in) {
    if (in.size() < VOLUME_FIXED_BYTES) {
        return fail("volume record of " + std::to_string(in.size()) + " bytes");
    }
    auto v = std::make_shared<Volume>();
    std::size_t voxels = 1;
    for (int a = 0; a < 3; ++a) {
        v->dims[a] = take<int32_t>(in);
        if (v->dims[a] < 1 || static_cast<std::size_t>(v->dims[a]) > DicomReaderLimits::MAX_VOXELS) {
            return fail("volume dimension " + std::to_string(v->dims[a]));
        }
        voxels *= static_cast<std::size_t>(v->dims[a]);
        if (voxels > DicomReaderLimits::MAX_VOXELS) {
            return fail("volume of more than " + std::to_string(DicomReaderLimits::MAX_VOXELS) + " voxels");
        }
    }
    for (int a = 0; a < 3; ++a) {
        v->spacingMm[a] = take<double>(in);
        if (!(std::isfinite(v->spacingMm[a]) && v->spacingMm[a] > 0)) {
            return fail("volume spacing not finite and positive");
        }
    }
    for (int a = 0; a < 3; ++a) {
        v->originLpsMm[a] = take<double>(in);
        if (!std::isfinite(v->originLpsMm[a])) {
            return fail("volume origin not finite");
        }
    }
    const uint32_t nameBytes = take<uint32_t>(in);
    if (nameBytes > in.size()) {
        return fail("volume name of " + std::to_string(nameBytes) + " bytes past the record's end");
    }
    v->name = std::string(in.substr(0, nameBytes));
    v->modality = std::string(in.substr(nameBytes));
    v->hu.reserve(std::min<std::size_t>(voxels, std::size_t{1} << 20));
    mVoxelCount = voxels;
    mVolume = std::move(v);
    mVoxelBytesDone = 0;
    mState = State::Voxels;
    return true;
}

proto::Result<std::shared_ptr<const Volume>> DicomReplyParser::finish() {
    if (failed()) {
        return makeError(ErrorCode::Internal, "bad reply: " + mProblem);
    }
    if (mState != State::Done) {
        return makeError(ErrorCode::Internal,
                         mState == State::Voxels
                             ? "bad reply: the voxels end after " + std::to_string(mVoxelBytesDone) + " of " +
                                   std::to_string(mVoxelCount * sizeof(int16_t)) + " bytes"
                             : std::string("bad reply: it ends before a volume or an error"));
    }
    if (mError) {
        return *mError;
    }
    return std::shared_ptr<const Volume>(std::move(mVolume));
}

}  // namespace slabcast::volume
