#include "ServerProcess.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <regex>

#include <gtest/gtest.h>

namespace slabcast::testing {

namespace {

using Clock = std::chrono::steady_clock;

int remainingMs(Clock::time_point deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    return left < 0 ? 0 : static_cast<int>(left);
}

pid_t spawn(const std::vector<std::string>& argv, int& stdoutFd, const std::string& stderrPath = "",
            const std::vector<std::pair<std::string, std::string>>& environment = {}) {
    int fds[2];
    if (pipe(fds) != 0) {
        return -1;
    }
    const pid_t pid = fork();
    if (pid == 0) {
        dup2(fds[1], STDOUT_FILENO);
        if (!stderrPath.empty()) {
            const int log = open(stderrPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            if (log >= 0) {
                dup2(log, STDERR_FILENO);
                close(log);
            }
        }
        for (const auto& [name, value] : environment) {
            setenv(name.c_str(), value.c_str(), 1);
        }
        close(fds[0]);
        close(fds[1]);
        std::vector<char*> args;
        for (const auto& a : argv) {
            args.push_back(const_cast<char*>(a.c_str()));
        }
        args.push_back(nullptr);
        execv(args[0], args.data());
        _exit(127);
    }
    close(fds[1]);
    stdoutFd = fds[0];
    return pid;
}

// Waits for a child to exit within the timeout; returns its exit code, or -1.
int waitExit(pid_t pid, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    int status = 0;
    while (true) {
        const pid_t r = waitpid(pid, &status, WNOHANG);
        if (r == pid) {
            return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        }
        if (r < 0 || Clock::now() >= deadline) {
            return -2;
        }
        // Polling a child's exit has no event to wait on without a SIGCHLD handler; a short poll on
        // nothing keeps this a bounded wait rather than a synchronising sleep.
        poll(nullptr, 0, 10);
    }
}

}  // namespace

std::string ServerProcess::serverPath() {
    return SLABCAST_SERVER_PATH;
}

ServerProcess::ServerProcess(const std::vector<std::string>& args, std::chrono::milliseconds timeout)
    : ServerProcess(args, Options{timeout, "", {}, 0, "127.0.0.1"}) {}

ServerProcess::ServerProcess(const std::vector<std::string>& args, const Options& options) {
    std::vector<std::string> argv = {serverPath(), "--port", std::to_string(options.port), "--bind",
                                     options.bindAddress};
    if (std::find(args.begin(), args.end(), "--log-level") == args.end()) {
        argv.insert(argv.end(), {"--log-level", "warn"});
    }
    argv.insert(argv.end(), args.begin(), args.end());
    const auto timeout = options.timeout;
    mPid = spawn(argv, mStdout, options.logPath, options.environment);
    if (mPid < 0) {
        ADD_FAILURE() << "cannot start " << serverPath();
        return;
    }
    const auto deadline = Clock::now() + timeout;
    std::string buffer;
    const std::regex ready(R"(slabcast-server ready port=(\d+))");
    while (Clock::now() < deadline) {
        pollfd p{mStdout, POLLIN, 0};
        if (poll(&p, 1, remainingMs(deadline)) <= 0) {
            break;
        }
        char chunk[512];
        const ssize_t n = read(mStdout, chunk, sizeof chunk);
        if (n <= 0) {
            break;  // the server exited before it was ready
        }
        buffer.append(chunk, static_cast<std::size_t>(n));
        std::smatch m;
        const auto eol = buffer.find('\n');
        if (eol != std::string::npos && std::regex_search(buffer, m, ready)) {
            mReadyLine = buffer.substr(0, eol);
            mPort = std::stoi(m[1]);
            return;
        }
    }
    ADD_FAILURE() << "slabcast-server printed no readiness line; output so far: " << buffer;
}

int ServerProcess::stop(std::chrono::milliseconds timeout) {
    if (mPid <= 0) {
        return -1;
    }
    kill(mPid, SIGTERM);
    int code = waitExit(mPid, timeout);
    if (code == -2) {
        kill(mPid, SIGKILL);
        waitExit(mPid, std::chrono::seconds(10));
        code = -1;
    }
    mPid = -1;
    if (mStdout >= 0) {
        close(mStdout);
        mStdout = -1;
    }
    return code;
}

ServerProcess::~ServerProcess() {
    stop();
}

ProgramResult runProgram(const std::vector<std::string>& argv, std::chrono::milliseconds timeout) {
    ProgramResult result;
    int fd = -1;
    const pid_t pid = spawn(argv, fd);
    if (pid < 0) {
        return result;
    }
    const auto deadline = Clock::now() + timeout;
    while (true) {
        pollfd p{fd, POLLIN, 0};
        const int r = poll(&p, 1, remainingMs(deadline));
        if (r <= 0) {
            kill(pid, SIGKILL);
            waitExit(pid, std::chrono::seconds(10));
            close(fd);
            return result;
        }
        char chunk[4096];
        const ssize_t n = read(fd, chunk, sizeof chunk);
        if (n <= 0) {
            break;
        }
        result.out.append(chunk, static_cast<std::size_t>(n));
    }
    close(fd);
    const int code = waitExit(pid, std::chrono::milliseconds(remainingMs(deadline) + 1000));
    result.status = code < 0 ? -1 : code;
    return result;
}

HttpReply httpGet(int port, const std::string& path, std::chrono::milliseconds timeout) {
    return httpRequest(port, "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n", timeout);
}

HttpReply httpGetBearer(int port, const std::string& path, const std::string& token,
                        std::chrono::milliseconds timeout) {
    return httpRequest(
        port, "GET " + path + " HTTP/1.0\r\nHost: 127.0.0.1\r\nAuthorization: Bearer " + token + "\r\n\r\n",
        timeout);
}

std::string websocketUpgradeRequest(const std::string& path, const std::string& subprotocols) {
    return "GET " + path +
           " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: Upgrade\r\nUpgrade: websocket\r\n"
           "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
           "Sec-WebSocket-Protocol: " +
           subprotocols + "\r\n\r\n";
}

HttpReply httpRequest(int port, const std::string& request, std::chrono::milliseconds timeout) {
    HttpReply reply;
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
        close(fd);
        return reply;
    }
    if (send(fd, request.data(), request.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(request.size())) {
        close(fd);
        return reply;
    }
    const auto deadline = Clock::now() + timeout;
    std::string response;
    while (true) {
        pollfd p{fd, POLLIN, 0};
        if (poll(&p, 1, remainingMs(deadline)) <= 0) {
            break;
        }
        char chunk[4096];
        const ssize_t n = recv(fd, chunk, sizeof chunk, 0);
        if (n <= 0) {
            break;
        }
        response.append(chunk, static_cast<std::size_t>(n));
    }
    close(fd);
    std::smatch m;
    if (std::regex_search(response, m, std::regex(R"(^HTTP/1\.[01] (\d{3}))"))) {
        reply.status = std::stoi(m[1]);
    }
    const auto body = response.find("\r\n\r\n");
    if (body != std::string::npos) {
        reply.body = response.substr(body + 4);
    }
    return reply;
}

}  // namespace slabcast::testing
