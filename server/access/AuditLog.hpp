#pragma once
// The access audit trail (--audit-log FILE): one JSON object a line, one line per event (connect,
// open, open_failed, close, token_reload), each with the time (RFC 3339, UTC, milliseconds) and a
// sequence number that grows by one a line from server start. What goes in a line is the caller's
// (identity, peer, session and volume ids: never a token or a file path).
//
// A line is written whole, with one write(2) on a descriptor opened O_APPEND, before the action it
// records is answered (the caller answers only when record() succeeded). A line that cannot be
// written is kept (at most MAX_PENDING of them, oldest dropped and counted) and written before the
// next one; until then the log is unavailable (unavailableReason), the server refuses new sessions
// and /readyz says why; retry() tries again.
//
// Rotation loses no line:
// - move and SIGHUP: lines go to the moved file until reopen() opens a new one at the path;
// - logrotate's copytruncate: O_APPEND writes land at the new end; and a line written between the
//   copy's end and the truncation is in neither file, so when a write finds the file shorter than
//   its last line's end, it first writes again the lines of the REWRITE_WINDOW before the last
//   write. The copy may hold some of them already: duplicates are whole, identical lines (same seq),
//   removed by `sort -u` or a SIEM's deduplication on seq.
//
// Threads: any; one mutex guards the descriptor and the queues.

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "slabcast/proto/Result.hpp"

namespace slabcast::access {

class AuditLog {
  public:
    static constexpr std::size_t MAX_PENDING = 4096;
    static constexpr std::chrono::milliseconds REWRITE_WINDOW{1000};
    static constexpr std::size_t MAX_RECENT = 4096;

    // Opens (creating with mode 0600) for appending; an error names the path and errno's text.
    static proto::Result<std::unique_ptr<AuditLog>> open(const std::string& path);
    ~AuditLog();
    AuditLog(const AuditLog&) = delete;
    AuditLog& operator=(const AuditLog&) = delete;

    // Adds "time" and "seq" to the event and writes it as one line. An error means the line is not
    // in the file (yet): the action it records must not go ahead.
    proto::Result<void> record(nlohmann::json event);
    // Writes the lines kept from failed writes; an error: still unavailable.
    proto::Result<void> retry();
    // Closes the file and opens the path again (after a rotation moved it away).
    proto::Result<void> reopen();

    // Empty while every line has been written; else why not ("audit log F: write: No space ...").
    std::string unavailableReason() const;
    uint64_t linesWritten() const;
    uint64_t linesDropped() const;  // kept lines dropped past MAX_PENDING
    const std::string& path() const { return mPath; }

  private:
    using Clock = std::chrono::steady_clock;
    struct Recent {
        Clock::time_point written;
        std::string line;
    };

    explicit AuditLog(std::string path) : mPath(std::move(path)) {}
    proto::Result<void> openLocked();
    proto::Result<void> flushLocked();
    proto::Result<void> writeLineLocked(const std::string& line);
    void rewriteAfterTruncationLocked();

    const std::string mPath;
    mutable std::mutex mMutex;
    int mFd = -1;
    bool mRegular = false;  // a regular file (truncation can be seen); /dev/full, a pipe: not
    int64_t mEnd = 0;       // the file's size after our last write
    uint64_t mSeq = 0;
    uint64_t mWritten = 0;
    uint64_t mDropped = 0;
    std::deque<std::string> mPending;  // lines whose write failed, oldest first
    std::deque<Recent> mRecent;        // lines written in the last REWRITE_WINDOW (at most MAX_RECENT)
    std::string mUnavailable;
};

// RFC 3339 UTC with milliseconds: 2026-12-23T22:15:03.123Z.
std::string rfc3339Utc(std::chrono::system_clock::time_point t);

}  // namespace slabcast::access
