#include "access/AuditLog.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace slabcast::access {

using proto::ErrorCode;
using proto::makeError;

std::string rfc3339Utc(std::chrono::system_clock::time_point t) {
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count();
    const std::time_t seconds = static_cast<std::time_t>(ms / 1000);
    std::tm utc{};
    gmtime_r(&seconds, &utc);
    char text[40];
    const std::size_t n = std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
    std::snprintf(text + n, sizeof text - n, ".%03dZ", static_cast<int>(ms % 1000));
    return text;
}

proto::Result<std::unique_ptr<AuditLog>> AuditLog::open(const std::string& path) {
    std::unique_ptr<AuditLog> log(new AuditLog(path));
    std::lock_guard lock(log->mMutex);
    if (auto r = log->openLocked(); !r) {
        return r.error();
    }
    return log;
}

AuditLog::~AuditLog() {
    if (mFd >= 0) {
        ::close(mFd);
    }
}

proto::Result<void> AuditLog::openLocked() {
    const int fd = ::open(mPath.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0600);
    if (fd < 0) {
        return makeError(ErrorCode::IoError, "audit log " + mPath + ": open: " + std::strerror(errno));
    }
    if (mFd >= 0) {
        ::close(mFd);
    }
    mFd = fd;
    struct stat st {};
    mRegular = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
    mEnd = mRegular ? static_cast<int64_t>(st.st_size) : 0;
    mRecent.clear();  // a new file: what the old one lost is not this one's to mend
    return {};
}

proto::Result<void> AuditLog::reopen() {
    std::lock_guard lock(mMutex);
    if (auto r = openLocked(); !r) {
        mUnavailable = r.error().message;
        return r;
    }
    return flushLocked();
}

void AuditLog::rewriteAfterTruncationLocked() {
    if (!mRegular || mRecent.empty()) {
        return;
    }
    struct stat st {};
    if (::fstat(mFd, &st) != 0 || static_cast<int64_t>(st.st_size) >= mEnd) {
        mEnd = static_cast<int64_t>(st.st_size);
        return;
    }
    // Truncated since our last write (copytruncate): the lines just before it may be in no file.
    const auto from = mRecent.back().written - REWRITE_WINDOW;
    std::deque<Recent> again;
    for (const auto& r : mRecent) {
        if (r.written >= from) {
            again.push_back(r);
        }
    }
    mRecent.clear();
    mEnd = static_cast<int64_t>(st.st_size);
    for (const auto& r : again) {
        if (!writeLineLocked(r.line)) {
            mPending.push_back(r.line);
        }
    }
}

proto::Result<void> AuditLog::writeLineLocked(const std::string& line) {
    ssize_t n = 0;
    do {
        n = ::write(mFd, line.data(), line.size());
    } while (n < 0 && errno == EINTR);
    if (n != static_cast<ssize_t>(line.size())) {
        const std::string why = n < 0 ? std::strerror(errno) : "short write";
        return makeError(ErrorCode::IoError, "audit log " + mPath + ": write: " + why);
    }
    if (mRegular) {
        // With O_APPEND the offset after the write is the file's end, whatever else appended.
        mEnd = static_cast<int64_t>(::lseek(mFd, 0, SEEK_CUR));
    }
    const auto now = Clock::now();
    mRecent.push_back({now, line});
    while (mRecent.size() > MAX_RECENT ||
           (!mRecent.empty() && mRecent.front().written < now - REWRITE_WINDOW)) {
        mRecent.pop_front();
    }
    mWritten++;
    return {};
}

proto::Result<void> AuditLog::flushLocked() {
    rewriteAfterTruncationLocked();
    while (!mPending.empty()) {
        if (auto r = writeLineLocked(mPending.front()); !r) {
            mUnavailable = r.error().message;
            return r;
        }
        mPending.pop_front();
    }
    mUnavailable.clear();
    return {};
}

proto::Result<void> AuditLog::record(nlohmann::json event) {
    std::lock_guard lock(mMutex);
    nlohmann::json line = {{"time", rfc3339Utc(std::chrono::system_clock::now())}, {"seq", ++mSeq}};
    line.update(event);
    std::string text = line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    text += '\n';
    mPending.push_back(std::move(text));
    while (mPending.size() > MAX_PENDING) {
        mPending.pop_front();
        mDropped++;
    }
    return flushLocked();
}

proto::Result<void> AuditLog::retry() {
    std::lock_guard lock(mMutex);
    return flushLocked();
}

std::string AuditLog::unavailableReason() const {
    std::lock_guard lock(mMutex);
    return mUnavailable;
}

uint64_t AuditLog::linesWritten() const {
    std::lock_guard lock(mMutex);
    return mWritten;
}

uint64_t AuditLog::linesDropped() const {
    std::lock_guard lock(mMutex);
    return mDropped;
}

}  // namespace slabcast::access
