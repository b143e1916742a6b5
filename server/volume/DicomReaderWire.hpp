#pragma once
// The reply slabcast-dicom-reader (the DICOM child process) writes on its stdout, and the parser
// the server reads it with. GDCM runs in the child because Debian builds it with assertions on: a
// file the structural check (DicomFileCheck) cannot vouch for may abort the process that reads it,
// and that must never be the server.
//
// The reply is a run of records, each `type (1 byte) | length (u32 LE) | payload`:
//   'F' the file about to be handed to GDCM (its path), so a crash can name it
//   'P' progress: f64 LE fraction in [0, 1], then text
//   'W' a warning (text)
//   'E' the load failed: u8 ErrorCode, then the message; the last record
//   'V' the volume: i32 LE dims[3], f64 LE spacingMm[3], f64 LE originLpsMm[3], u32 LE name length,
//       name, modality (the rest); then, outside any record, dims.x * dims.y * dims.z int16 LE HU
//       values, and nothing after them
// The parser trusts nothing in it: every length has a limit, the voxel count is checked against
// MAX_VOXELS, the voxels' memory grows only as their bytes arrive (a reply that claims 4 GiB and
// sends nothing costs nothing), and a reply that ends early or runs on is refused.
// Not thread-safe; one parser per reply.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "slabcast/proto/Result.hpp"
#include "volume/Volume.hpp"

namespace slabcast::volume {

struct DicomReaderLimits {
    static constexpr std::size_t MAX_VOXELS = std::size_t{1} << 31;  // the series loader's own limit
    static constexpr std::size_t MAX_RECORD_BYTES = std::size_t{1} << 20;
};

// Child side: writes records to a file descriptor (blocking, whole records). Write errors are
// ignored: a parent that stopped reading has already decided the outcome.
class DicomReplyWriter {
  public:
    explicit DicomReplyWriter(int fd) : mFd(fd) {}
    void file(const std::string& path) const;
    void progress(double fraction, const std::string& what) const;
    void warning(const std::string& message) const;
    void error(const proto::Error& error) const;
    void volume(const Volume& volume) const;

  private:
    void record(char type, std::string_view payload) const;
    void writeAll(const void* data, std::size_t bytes) const;
    int mFd;
};

// Parent side: fed the reply's bytes as they arrive. Callbacks fire as records complete.
class DicomReplyParser {
  public:
    std::function<void(double fraction, const std::string& what)> onProgress;
    std::function<void(const std::string& message)> onWarning;

    // False once the reply is malformed (problem() says how); later bytes are ignored.
    bool feed(const uint8_t* data, std::size_t bytes);
    // The outcome once the reply has ended (the pipe closed): the volume, the child's error, or a
    // problem with the reply itself (ErrorCode::Internal, "bad reply: ...").
    proto::Result<std::shared_ptr<const Volume>> finish();

    const std::string& lastFile() const { return mLastFile; }
    bool failed() const { return !mProblem.empty(); }
    const std::string& problem() const { return mProblem; }
    bool complete() const { return mState == State::Done; }

  private:
    enum class State { Header, Payload, Voxels, Done };
    bool fail(std::string problem);
    bool takeRecord();
    bool takeVolume(std::string_view payload);
    void appendVoxelBytes(const char* data, std::size_t bytes);

    State mState = State::Header;
    std::string mPending;  // the header or payload being assembled
    char mType = 0;
    std::size_t mLength = 0;
    std::string mLastFile;
    std::string mProblem;
    std::unique_ptr<proto::Error> mError;
    std::shared_ptr<Volume> mVolume;
    std::size_t mVoxelCount = 0;  // what the volume record announced
    std::size_t mVoxelBytesDone = 0;
    char mOddByte = 0;  // the first byte of a voxel split between two reads
};

}  // namespace slabcast::volume
