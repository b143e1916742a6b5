#pragma once
// Runs a command line the way a user's shell would and returns its exit status and everything it
// printed (stdout and stderr together): the command-line tests' one way to run a program.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace slabcast::testing {

struct CommandRun {
    int exitCode = -1;   // -1: did not start or did not exit normally
    std::string output;  // stdout and stderr together
};

inline CommandRun runCommand(const std::string& commandLine) {
    CommandRun r;
    FILE* p = popen((commandLine + " 2>&1").c_str(), "r");
    if (!p) {
        return r;
    }
    std::array<char, 4096> buf{};
    while (fgets(buf.data(), buf.size(), p)) {
        r.output += buf.data();
    }
    const int status = pclose(p);
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

}  // namespace slabcast::testing
