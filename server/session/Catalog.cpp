#include "session/Catalog.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <functional>

namespace slabcast::session {

namespace {

// A short id from a source: the file name without its volume extensions, lower case, [a-z0-9_-].
std::string idFor(const std::string& source) {
    if (source.rfind("phantom", 0) == 0) {
        std::string id = source;
        std::replace(id.begin(), id.end(), ':', '-');
        return id;
    }
    std::string name = std::filesystem::path(source).filename().string();
    if (name.empty()) {
        name = std::filesystem::path(source).parent_path().filename().string();
    }
    for (const char* ext : {".gz", ".nii", ".nrrd", ".nhdr"}) {
        const std::string e = ext;
        if (name.size() > e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0) {
            name.resize(name.size() - e.size());
        }
    }
    std::string id;
    for (char c : name) {
        const auto u = static_cast<unsigned char>(c);
        id += std::isalnum(u) ? static_cast<char>(std::tolower(u)) : (c == '-' ? '-' : '_');
    }
    return id.empty() ? "volume" : id;
}

// What --catalog lists: DICOM series folders and the single-file formats the loaders read.
bool looksLikeVolume(const std::filesystem::path& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
        return true;
    }
    const std::string name = path.filename().string();
    for (const char* ext : {".nii", ".nii.gz", ".nrrd", ".nhdr"}) {
        const std::string e = ext;
        if (name.size() > e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0) {
            return true;
        }
    }
    return false;
}

}  // namespace

int Catalog::add(std::string id, std::string source, bool listed) {
    std::string unique = id;
    for (int n = 2; find(unique); ++n) {
        unique = id + "-" + std::to_string(n);
    }
    mEntries.push_back({unique, unique, std::move(source), listed});
    return static_cast<int>(mEntries.size()) - 1;
}

proto::Result<Catalog> Catalog::list(const std::vector<std::string>& sources, const std::string& catalogDir,
                                     const std::function<void(const std::string&)>& warn) {
    Catalog catalog;
    for (const auto& source : sources) {
        catalog.add(idFor(source), source, false);
    }
    if (!catalogDir.empty()) {
        std::error_code ec;
        std::vector<std::filesystem::path> paths;
        for (const auto& entry : std::filesystem::directory_iterator(catalogDir, ec)) {
            paths.push_back(entry.path());
        }
        if (ec) {
            return proto::makeError(proto::ErrorCode::NotFound,
                                    "--catalog " + catalogDir + ": " + ec.message());
        }
        std::sort(paths.begin(), paths.end());
        for (const auto& path : paths) {
            if (path.filename().string().rfind('.', 0) == 0) {
                continue;
            }
            if (!looksLikeVolume(path)) {
                if (warn) {
                    warn("catalogue entry " + path.filename().string() +
                         " skipped: not a folder, .nii, .nii.gz, .nrrd or .nhdr");
                }
                continue;
            }
            catalog.add(idFor(path.string()), path.string(), true);
        }
    }
    return catalog;
}

std::optional<int> Catalog::find(const std::string& id) const {
    for (std::size_t i = 0; i < mEntries.size(); ++i) {
        if (mEntries[i].id == id) {
            return static_cast<int>(i);
        }
    }
    return std::nullopt;
}

}  // namespace slabcast::session
