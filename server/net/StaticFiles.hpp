#pragma once
// Which file under the web root an HTTP path names, if any: the only place the server turns client
// input into a file path. Refuses anything that could leave the root (.., hidden names, backslashes,
// NUL, symlinks pointing outside) and anything that is not a regular file. Pure; any thread.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace slabcast::net {

std::optional<std::filesystem::path> resolveStaticPath(const std::filesystem::path& root,
                                                       std::string_view uriPath);

// A Content-Type for a file name (html, js, mjs, css, json, png, jpg, svg, wasm, txt; else octet-stream).
const char* mimeTypeFor(const std::filesystem::path& path);

}  // namespace slabcast::net
