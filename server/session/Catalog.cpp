#include "session/Catalog.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <functional>

#include <nlohmann/json.hpp>

#include "volume/VolumeLoader.hpp"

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

}  // namespace

void Catalog::add(std::string id, std::shared_ptr<const volume::Volume> volume) {
    std::string unique = id;
    for (int n = 2; find(unique); ++n) {
        unique = id + "-" + std::to_string(n);
    }
    std::string name = volume->name.empty() ? unique : volume->name;
    mEntries.push_back({unique, std::move(name), std::move(volume)});
}

proto::Result<Catalog> Catalog::load(const std::vector<std::string>& sources, const std::string& catalogDir,
                                     const std::function<void(const std::string&)>& warn) {
    Catalog catalog;
    volume::LoadOptions options;
    options.warn = warn;
    for (const auto& source : sources) {
        auto v = volume::loadVolume(source, options);
        if (!v) {
            return v.error();
        }
        catalog.add(idFor(source), std::move(v.value()));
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
            auto v = volume::loadVolume(path.string(), options);
            if (!v) {
                if (warn) {
                    warn("catalogue entry " + path.filename().string() + " skipped: " + v.error().message);
                }
                continue;
            }
            catalog.add(idFor(path.string()), std::move(v.value()));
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

nlohmann::json Catalog::toJson() const {
    auto out = nlohmann::json::array();
    for (const auto& e : mEntries) {
        const auto& v = *e.volume;
        out.push_back({{"id", e.id},
                       {"name", e.name},
                       {"dims", {v.dims.x, v.dims.y, v.dims.z}},
                       {"spacing_mm", {v.spacingMm.x, v.spacingMm.y, v.spacingMm.z}},
                       {"modality", v.modality}});
    }
    return out;
}

}  // namespace slabcast::session
