#include "NginxProcess.hpp"

#include <fcntl.h>
#include <grp.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "ServerProcess.hpp"

namespace slabcast::testing {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr uid_t NOBODY = 65534;

std::string readFile(const fs::path& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

void writeFile(const fs::path& path, const std::string& text) {
    std::ofstream(path) << text;
}

// Replaces every occurrence; fails the test when there is none (the shipped file changed shape).
std::string replaceAll(std::string text, const std::string& from, const std::string& to,
                       const std::string& file) {
    std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << file << " no longer holds \"" << from << "\"";
    while (at != std::string::npos) {
        text.replace(at, from.size(), to);
        at = text.find(from, at + to.size());
    }
    return text;
}

// 0 when the child has exited (and is reaped), else -1.
int reapIfExited(pid_t pid) {
    int status = 0;
    return waitpid(pid, &status, WNOHANG) == pid ? 0 : -1;
}

}  // namespace

int pickFreePort() {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    socklen_t len = sizeof a;
    int port = 0;
    if (fd >= 0 && bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
        getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0) {
        port = ntohs(a.sin_port);
    }
    if (fd >= 0) {
        close(fd);
    }
    return port;
}

NginxProcess::NginxProcess(const std::string& nginxPath, const std::string& configDir,
                           const std::vector<int>& backendPorts) {
    char pattern[] = "/tmp/slabcast-nginx-XXXXXX";
    if (!mkdtemp(pattern) || backendPorts.size() != 3) {
        ADD_FAILURE() << "cannot make nginx's prefix, or not three backends";
        return;
    }
    mPrefix = pattern;
    const fs::path from(configDir);
    const fs::path to(mPrefix);
    std::string upstreams = readFile(from / "upstreams-local-3.conf");
    for (int i = 0; i < 3; ++i) {
        upstreams = replaceAll(upstreams, "127.0.0.1:" + std::to_string(8771 + i),
                               "127.0.0.1:" + std::to_string(backendPorts[static_cast<std::size_t>(i)]),
                               "upstreams-local-3.conf");
    }
    writeFile(to / "upstreams-local-3.conf", upstreams);
    writeFile(to / "nginx.conf", readFile(from / "nginx.conf"));
    const std::string routing = readFile(from / "slabcast-routing.conf");
    // The listen port may be taken between pickFreePort and nginx's bind: a second try with another.
    for (int attempt = 0; attempt < 2 && mPort == 0; ++attempt) {
        const int port = pickFreePort();
        writeFile(to / "slabcast-routing.conf",
                  replaceAll(routing, "listen 127.0.0.1:8770;",
                             "listen 127.0.0.1:" + std::to_string(port) + ";", "slabcast-routing.conf"));
        mPort = port;
        if (!start(nginxPath)) {
            stop();
            mPort = 0;
        }
    }
    if (mPort == 0) {
        ADD_FAILURE() << "nginx did not come up:\n" << logs();
    }
}

bool NginxProcess::start(const std::string& nginxPath) {
    // nginx runs as nobody when we are root (the test's promise: not as root), so the prefix is theirs.
    const bool root = geteuid() == 0;
    if (root) {
        for (const auto& entry : fs::recursive_directory_iterator(mPrefix)) {
            (void)chown(entry.path().c_str(), NOBODY, NOBODY);
        }
        (void)chown(mPrefix.c_str(), NOBODY, NOBODY);
    }
    const std::string out = mPrefix + "/stderr.log";
    mPid = fork();
    if (mPid == 0) {
        if (root && (setgroups(0, nullptr) != 0 || setgid(NOBODY) != 0 || setuid(NOBODY) != 0)) {
            _exit(126);
        }
        const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) {
            dup2(fd, STDOUT_FILENO);
            dup2(fd, STDERR_FILENO);
        }
        const std::string errorLog = mPrefix + "/error.log";
        const std::string conf = mPrefix + "/nginx.conf";
        execl(nginxPath.c_str(), "nginx", "-p", mPrefix.c_str(), "-e", errorLog.c_str(), "-c", conf.c_str(),
              "-g", "daemon off;", static_cast<char*>(nullptr));
        _exit(127);
    }
    if (mPid < 0) {
        return false;
    }
    // Up when /healthz answers 200 through it (from one of the backends); gone when it exits.
    const auto deadline = Clock::now() + std::chrono::seconds(15);
    while (Clock::now() < deadline) {
        if (reapIfExited(mPid) == 0) {
            mPid = -1;
            return false;
        }
        if (httpGet(mPort, "/healthz", std::chrono::seconds(2)).status == 200) {
            return true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));  // polling a state, bounded
    }
    return false;
}

void NginxProcess::stop() {
    if (mPid <= 0) {
        return;
    }
    kill(mPid, SIGTERM);  // fast shutdown: websockets would hold a graceful one (SIGQUIT) open
    const auto deadline = Clock::now() + std::chrono::seconds(10);
    while (reapIfExited(mPid) != 0) {
        if (Clock::now() >= deadline) {
            kill(mPid, SIGKILL);
            int status = 0;
            waitpid(mPid, &status, 0);
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    mPid = -1;
}

NginxProcess::~NginxProcess() {
    stop();
    if (!mPrefix.empty()) {
        std::error_code ignored;
        fs::remove_all(mPrefix, ignored);
    }
}

std::string NginxProcess::logs() const {
    return "--- nginx stderr\n" + readFile(fs::path(mPrefix) / "stderr.log") + "--- error.log\n" +
           readFile(fs::path(mPrefix) / "error.log") + "--- access.log\n" +
           readFile(fs::path(mPrefix) / "access.log");
}

}  // namespace slabcast::testing
