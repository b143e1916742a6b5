#include "volume/DicomReaderProcess.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <vector>

#include "volume/DicomFileCheck.hpp"
#include "volume/DicomReaderWire.hpp"

extern char** environ;

namespace slabcast::volume {

namespace {

namespace fs = std::filesystem;
using proto::ErrorCode;
using proto::makeError;

constexpr const char* READER_NAME = "slabcast-dicom-reader";
// Enough of the child's stderr to quote GDCM's assertion, not enough to hold a flood.
constexpr std::size_t STDERR_TAIL_BYTES = 4096;

bool isExecutable(const std::string& path) {
    return !path.empty() && ::access(path.c_str(), X_OK) == 0;
}

std::string besideThisExecutable() {
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string() : (self.parent_path() / READER_NAME).string();
}

// A closed-on-exec pipe; both ends closed by the destructor.
struct Pipe {
    int fd[2] = {-1, -1};
    bool open() { return ::pipe2(fd, O_CLOEXEC) == 0; }
    void close(int end) {
        if (fd[end] >= 0) {
            ::close(fd[end]);
            fd[end] = -1;
        }
    }
    ~Pipe() {
        close(0);
        close(1);
    }
};

std::string signalText(int sig) {
    const char* abbrev = sigabbrev_np(sig);
    return "signal " + std::to_string(sig) + (abbrev != nullptr ? std::string(" (SIG") + abbrev + ")" : "");
}

// The last non-empty line of the child's stderr (GDCM's assertion message), or "".
std::string lastLine(std::string text) {
    while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' ')) {
        text.pop_back();
    }
    const auto nl = text.find_last_of('\n');
    return nl == std::string::npos ? text : text.substr(nl + 1);
}

struct Child {
    pid_t pid = -1;
    int status = 0;
    bool reaped = false;

    void kill() const {
        if (pid > 0 && !reaped) {
            ::kill(pid, SIGKILL);
        }
    }
    void reap() {
        while (pid > 0 && !reaped) {
            if (::waitpid(pid, &status, 0) == pid) {
                reaped = true;
            } else if (errno != EINTR) {
                reaped = true;  // ECHILD: someone else reaped it (SIGCHLD ignored); nothing to report
                status = 0;
            }
        }
    }
    ~Child() {
        kill();
        reap();
    }
};

proto::Result<void> spawnReader(const std::string& reader, const std::string& path, Pipe& out, Pipe& err,
                                Child& child) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, out.fd[1], 1);
    posix_spawn_file_actions_adddup2(&actions, err.fd[1], 2);
    // Nothing else of the server's (its listening socket, clients' sockets) stays open in the child.
    posix_spawn_file_actions_addclosefrom_np(&actions, 3);
    // The server blocks SIGTERM/SIGINT in its threads and ignores SIGPIPE; the child starts clean.
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t none;
    sigset_t all;
    sigemptyset(&none);
    sigfillset(&all);
    posix_spawnattr_setsigmask(&attr, &none);
    posix_spawnattr_setsigdefault(&attr, &all);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
    std::vector<std::string> args = {reader, path};
    std::vector<char*> argv;
    for (auto& a : args) {
        argv.push_back(a.data());
    }
    argv.push_back(nullptr);
    const int rc = posix_spawn(&child.pid, reader.c_str(), &actions, &attr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    if (rc != 0) {
        child.pid = -1;
        return makeError(ErrorCode::Internal, path + ": cannot start " + reader + ": " + std::strerror(rc));
    }
    out.close(1);
    err.close(1);
    return {};
}

double timeLimitS(const LoadOptions& options) {
    if (options.dicomTimeLimitS > 0) {
        return options.dicomTimeLimitS;
    }
    if (const char* env = std::getenv("SLABCAST_DICOM_TIME_LIMIT_S"); env != nullptr && std::atof(env) > 0) {
        return std::atof(env);
    }
    return DEFAULT_DICOM_TIME_LIMIT_S;
}

}  // namespace

proto::Result<std::string> findDicomReader(const LoadOptions& options) {
    std::vector<std::string> tried;
    const char* env = std::getenv("SLABCAST_DICOM_READER");
    for (const std::string& candidate :
         {options.dicomReader, std::string(env != nullptr ? env : ""), besideThisExecutable(),
          std::string(SLABCAST_DICOM_READER_BUILD_PATH)}) {
        if (isExecutable(candidate)) {
            return candidate;
        }
        if (!candidate.empty()) {
            tried.push_back(candidate);
        }
    }
    std::string list;
    for (const auto& t : tried) {
        list += (list.empty() ? "" : ", ") + t;
    }
    return makeError(ErrorCode::Internal, std::string(READER_NAME) + " not found (tried " + list +
                                              "; set SLABCAST_DICOM_READER to its path)");
}

proto::Result<std::shared_ptr<const Volume>> loadDicomSeries(const std::string& path,
                                                             const LoadOptions& options) {
    // A single file the structural check refuses needs no child: the check is slabcast's own code,
    // reads no value and cannot abort, and starting GDCM costs tens of milliseconds. The error is
    // the one the child would give (readDicomSliceHeader's).
    std::error_code ec;
    if (!fs::is_directory(path, ec)) {
        if (const DicomFileVerdict v = checkDicomFile(path); v.kind != DicomFileVerdict::Kind::Ok) {
            return makeError(
                v.kind == DicomFileVerdict::Kind::NotDicom ? ErrorCode::Unsupported : ErrorCode::CorruptData,
                path + ": " + v.problem);
        }
    }
    auto reader = findDicomReader(options);
    if (!reader) {
        return makeError(reader.error().code, path + ": " + reader.error().message);
    }
    Pipe out;
    Pipe err;
    if (!out.open() || !err.open()) {
        return makeError(ErrorCode::Internal, path + ": pipe: " + std::strerror(errno));
    }
    Child child;
    if (auto ok = spawnReader(*reader, path, out, err, child); !ok) {
        return ok.error();
    }

    DicomReplyParser parser;
    parser.onProgress = options.progress;
    parser.onWarning = options.warn;
    std::string stderrTail;
    const double limitS = timeLimitS(options);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(limitS);
    bool timedOut = false;
    std::vector<uint8_t> buffer(std::size_t{1} << 18);
    while (out.fd[0] >= 0 || err.fd[0] >= 0) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) {
            timedOut = true;
            break;
        }
        std::array<pollfd, 2> fds{{{out.fd[0], POLLIN, 0}, {err.fd[0], POLLIN, 0}}};
        const int n =
            ::poll(fds.data(), fds.size(), static_cast<int>(std::min<long long>(left.count(), 1000)));
        if (n < 0 && errno != EINTR) {
            return makeError(ErrorCode::Internal, path + ": poll: " + std::strerror(errno));
        }
        for (int end = 0; end < 2; ++end) {
            if (fds[end].fd < 0 || (fds[end].revents & (POLLIN | POLLHUP | POLLERR)) == 0) {
                continue;
            }
            const ssize_t got = ::read(fds[end].fd, buffer.data(), buffer.size());
            if (got < 0 && errno == EINTR) {
                continue;
            }
            if (got <= 0) {
                (end == 0 ? out : err).close(0);
                continue;
            }
            if (end == 1) {
                stderrTail.append(reinterpret_cast<const char*>(buffer.data()),
                                  static_cast<std::size_t>(got));
                if (stderrTail.size() > STDERR_TAIL_BYTES) {
                    stderrTail.erase(0, stderrTail.size() - STDERR_TAIL_BYTES);
                }
            } else if (!parser.feed(buffer.data(), static_cast<std::size_t>(got))) {
                out.close(0);  // a bad reply: nothing the child says after it can be trusted
                err.close(0);
            }
        }
    }
    if (timedOut || parser.failed()) {
        child.kill();
    }
    child.reap();

    const std::string file = parser.lastFile().empty() ? path : parser.lastFile();
    const std::string gdcmSaid = lastLine(stderrTail);
    const std::string quoted = gdcmSaid.empty() ? std::string() : ": " + gdcmSaid;
    if (timedOut) {
        return makeError(ErrorCode::IoError, file + ": the DICOM reader took longer than " +
                                                 std::to_string(static_cast<int>(limitS)) +
                                                 " s on this file and was stopped");
    }
    if (parser.failed()) {
        return makeError(ErrorCode::Internal,
                         file + ": the DICOM reader sent a bad reply (" + parser.problem() + ")");
    }
    if (WIFSIGNALED(child.status)) {
        return makeError(ErrorCode::CorruptData,
                         file + ": the DICOM reader crashed on this file (" +
                             signalText(WTERMSIG(child.status)) + quoted +
                             "); the file is corrupt or not a DICOM file GDCM can read");
    }
    if (!parser.complete()) {
        const int code = WIFEXITED(child.status) ? WEXITSTATUS(child.status) : -1;
        return makeError(ErrorCode::Internal, file + ": the DICOM reader exited (status " +
                                                  std::to_string(code) + ") before it replied" + quoted);
    }
    return parser.finish();
}

}  // namespace slabcast::volume
