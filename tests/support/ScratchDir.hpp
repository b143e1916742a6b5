#pragma once
// A fresh, empty folder for a test's files under the system's temporary folder, named for its use and
// this process (so that suites running side by side never share one), and removed with everything
// in it when the object goes: a fixture holds one as a member.

#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace slabcast::testing {

class ScratchDir {
  public:
    // The folder slabcast-<name>-<pid>; whatever an earlier run left there is removed first.
    explicit ScratchDir(const std::string& name)
        : mPath(std::filesystem::temp_directory_path() /
                ("slabcast-" + name + "-" + std::to_string(::getpid()))) {
        std::filesystem::remove_all(mPath);
        std::filesystem::create_directories(mPath);
    }
    ~ScratchDir() {
        std::error_code ignored;  // a destructor must not throw; a folder left behind harms nothing
        std::filesystem::remove_all(mPath, ignored);
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;

    const std::filesystem::path& path() const { return mPath; }

  private:
    std::filesystem::path mPath;
};

}  // namespace slabcast::testing
