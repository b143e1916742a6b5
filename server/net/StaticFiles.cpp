#include "net/StaticFiles.hpp"

#include <system_error>

namespace slabcast::net {

std::optional<std::filesystem::path> resolveStaticPath(const std::filesystem::path& root,
                                                       std::string_view uriPath) {
    if (root.empty() || uriPath.empty() || uriPath.front() != '/' || uriPath.size() > 1024) {
        return std::nullopt;
    }
    std::string relative(uriPath.substr(1));
    if (relative.empty() || relative.back() == '/') {
        relative += "index.html";
    }
    // Segment by segment: nothing empty, nothing starting with a dot (.., ., .git), no backslash or NUL.
    std::size_t start = 0;
    while (start <= relative.size()) {
        const std::size_t end = std::min(relative.find('/', start), relative.size());
        const std::string_view segment(relative.data() + start, end - start);
        if (segment.empty() || segment.front() == '.') {
            return std::nullopt;
        }
        for (char c : segment) {
            if (c == '\\' || c == '\0' || c == ':' || static_cast<unsigned char>(c) < 0x20) {
                return std::nullopt;
            }
        }
        start = end + 1;
    }
    std::error_code ec;
    const auto canonicalRoot = std::filesystem::canonical(root, ec);
    if (ec) {
        return std::nullopt;
    }
    const auto candidate = std::filesystem::canonical(canonicalRoot / relative, ec);
    if (ec) {
        return std::nullopt;
    }
    // Symlinks are resolved by canonical(); what they lead to must still be inside the root.
    const auto rootText = canonicalRoot.string() + "/";
    if (candidate.string().rfind(rootText, 0) != 0 || !std::filesystem::is_regular_file(candidate, ec)) {
        return std::nullopt;
    }
    return candidate;
}

const char* mimeTypeFor(const std::filesystem::path& path) {
    const std::string ext = path.extension().string();
    if (ext == ".html" || ext == ".htm")
        return "text/html; charset=utf-8";
    if (ext == ".js" || ext == ".mjs")
        return "text/javascript; charset=utf-8";
    if (ext == ".css")
        return "text/css; charset=utf-8";
    if (ext == ".json")
        return "application/json";
    if (ext == ".png")
        return "image/png";
    if (ext == ".jpg" || ext == ".jpeg")
        return "image/jpeg";
    if (ext == ".svg")
        return "image/svg+xml";
    if (ext == ".wasm")
        return "application/wasm";
    if (ext == ".txt")
        return "text/plain; charset=utf-8";
    return "application/octet-stream";
}

}  // namespace slabcast::net
