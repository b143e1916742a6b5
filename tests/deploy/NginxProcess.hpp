#pragma once
// Debian's nginx with the shipped routing configuration (deploy/nginx/) in front of given backends,
// for tests: the three files are copied into a scratch prefix with the ready-made upstream list's
// three ports (8771..8773) and the listen port (8770) replaced by the test's, and nginx runs there in
// the foreground (`nginx -p DIR -e DIR/error.log -c DIR/nginx.conf -g 'daemon off;'`), as the user
// nobody when the test runs as root. Waits (with a timeout) until /healthz answers through it.
// Stops it with SIGQUIT (then SIGKILL) on destruction. One thread.

#include <sys/types.h>

#include <string>
#include <vector>

namespace slabcast::testing {

class NginxProcess {
  public:
    // backendPorts: three ports, in the order of upstreams-local-3.conf. Fails the test (ADD_FAILURE)
    // and leaves port() == 0 when nginx does not come up.
    NginxProcess(const std::string& nginxPath, const std::string& configDir,
                 const std::vector<int>& backendPorts);
    ~NginxProcess();
    NginxProcess(const NginxProcess&) = delete;
    NginxProcess& operator=(const NginxProcess&) = delete;

    int port() const { return mPort; }
    // nginx's error log and access log (upstream=ADDR per request), for failure messages.
    std::string logs() const;

  private:
    bool start(const std::string& nginxPath);
    void stop();

    std::string mPrefix;
    pid_t mPid = -1;
    int mPort = 0;
};

// A port that was free a moment ago on 127.0.0.1 (nginx cannot be told to take any free port).
int pickFreePort();

}  // namespace slabcast::testing
