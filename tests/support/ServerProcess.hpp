#pragma once
// Starts slabcast-server as a child process on 127.0.0.1 with --port 0 and waits (with a timeout,
// never a sleep) for its readiness line, which names the port. Stops it with SIGTERM on destruction.

#include <sys/types.h>

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace slabcast::testing {

class ServerProcess {
  public:
    struct Options {
        std::chrono::milliseconds timeout = std::chrono::seconds(60);
        std::string logPath;                                           // the server's log (stderr) goes here
        std::vector<std::pair<std::string, std::string>> environment;  // set in the server's environment
        int port = 0;  // 0: any free one; a fixed one brings a server back where its clients reconnect
        std::string bindAddress = "127.0.0.1";  // another only inside a network namespace of the test's
    };
    // args are appended to: slabcast-server --port 0 --bind 127.0.0.1 (Options::port and bindAddress for
    // others) (and
    // --log-level warn unless args name a --log-level). Fails the test (ADD_FAILURE) and leaves port() == 0
    // when the readiness line does not come within the timeout.
    explicit ServerProcess(const std::vector<std::string>& args,
                           std::chrono::milliseconds timeout = std::chrono::seconds(60));
    ServerProcess(const std::vector<std::string>& args, const Options& options);
    ~ServerProcess();
    ServerProcess(const ServerProcess&) = delete;
    ServerProcess& operator=(const ServerProcess&) = delete;

    int port() const { return mPort; }
    pid_t pid() const { return mPid; }  // e.g. to kill it without warning (tests/deploy)
    const std::string& readyLine() const { return mReadyLine; }
    // Sends SIGTERM and waits for the exit; returns the exit status (-1 on timeout or a signal death).
    int stop(std::chrono::milliseconds timeout = std::chrono::seconds(20));

    static std::string serverPath();

  private:
    pid_t mPid = -1;
    int mStdout = -1;
    int mPort = 0;
    std::string mReadyLine;
};

// Runs a program to completion (bounded by timeout; killed after), capturing its stdout.
struct ProgramResult {
    int status = -1;  // exit code, or -1 when killed or not started
    std::string out;
};
ProgramResult runProgram(const std::vector<std::string>& argv, std::chrono::milliseconds timeout);

// A minimal HTTP/1.0 GET against 127.0.0.1:port; returns the status code and body (0 on failure).
struct HttpReply {
    int status = 0;
    std::string body;
};
HttpReply httpGet(int port, const std::string& path,
                  std::chrono::milliseconds timeout = std::chrono::seconds(10));
// httpGet with Authorization: Bearer token (/metrics on a server with tokens).
HttpReply httpGetBearer(int port, const std::string& path, const std::string& token,
                        std::chrono::milliseconds timeout = std::chrono::seconds(10));
// Sends a whole request as given (e.g. a websocket upgrade) and reads the reply until the server
// closes or the timeout passes.
HttpReply httpRequest(int port, const std::string& request,
                      std::chrono::milliseconds timeout = std::chrono::seconds(10));
// The websocket upgrade a browser sends for `path`, offering these subprotocols, as the text of a
// request for httpRequest: a test reads a refused handshake's status and reason with it.
std::string websocketUpgradeRequest(const std::string& path = "/stream",
                                    const std::string& subprotocols = "slabcast");

}  // namespace slabcast::testing
