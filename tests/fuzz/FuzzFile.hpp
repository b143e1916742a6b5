#pragma once
// The volume loaders read files by name, so their fuzz targets write each input to one temporary
// file per process (named with the extension the loader dispatches on) and hand over its path.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace slabcast::fuzz {

inline std::string writeFuzzFile(const uint8_t* data, std::size_t size, const std::string& extension) {
    static const std::string path = "/tmp/slabcast-fuzz-" + std::to_string(::getpid()) + extension;
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f != nullptr) {
        if (size > 0) {
            std::fwrite(data, 1, size, f);
        }
        std::fclose(f);
    }
    return path;
}

}  // namespace slabcast::fuzz
