#include "session/Catalog.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <functional>

#include <fstream>

#include <openssl/evp.h>
#include <nlohmann/json.hpp>

namespace slabcast::session {

namespace {

// The file or folder name without its volume extensions: the display name until the volume is
// loaded.
std::string displayNameFor(const std::string& source) {
    if (source.rfind("phantom", 0) == 0) {
        return source;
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
    return name.empty() ? "volume" : name;
}

// An opaque id: "v" and the first 12 hex digits of the SHA-256 of `key`. A folder name is often an
// accession number or a patient's name, and ids go into metrics labels, URLs and logs. The digest is
// not a secret (a name can be guessed and hashed); it keeps names out of what is shipped and kept.
std::string opaqueId(const std::string& key) {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int length = 0;
    if (EVP_Digest(key.data(), key.size(), digest, &length, EVP_sha256(), nullptr) != 1 || length < 6) {
        return "volume";
    }
    char text[16];
    std::snprintf(text, sizeof text, "v%02x%02x%02x%02x%02x%02x", digest[0], digest[1], digest[2], digest[3],
                  digest[4], digest[5]);
    return text;
}

// The phantom's id is its spec ("phantom-64x64x16": no patient in it). A file or folder's is opaque:
// of its name within the catalogue folder (so that every server mounting the catalogue anywhere
// gives it the same id, as routing by ?volume= needs), or of its absolute path for --volume.
std::string idFor(const std::string& source, const std::string& catalogDir) {
    if (source.rfind("phantom", 0) == 0) {
        std::string id = source;
        std::replace(id.begin(), id.end(), ':', '-');
        return id;
    }
    if (!catalogDir.empty()) {
        return opaqueId("catalog:" + std::filesystem::path(source).filename().string());
    }
    std::error_code ec;
    const auto absolute = std::filesystem::absolute(source, ec);
    return opaqueId("volume:" + (ec ? source : absolute.lexically_normal().string()));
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

bool validId(const std::string& id) {
    return !id.empty() && id.size() <= 128 && std::all_of(id.begin(), id.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    });
}

// The catalogue folder's catalog.json, when it has one: {"volumes": {"ENTRY": {"id": ..., "name":
// ...}}}, by entry (file or folder) name; both keys optional. Nothing when there is no file.
proto::Result<nlohmann::json> readCatalogFile(const std::filesystem::path& dir) {
    const auto path = dir / Catalog::CATALOG_FILE;
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        return nlohmann::json::object();
    }
    const std::string where = std::string(Catalog::CATALOG_FILE) + " in the catalogue folder";
    std::ifstream in(path);
    nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
    if (doc.is_discarded() || !doc.is_object() ||
        !doc.value("volumes", nlohmann::json::object()).is_object()) {
        return proto::makeError(
            proto::ErrorCode::BadJson,
            where + ": not JSON of the form {\"volumes\": {\"ENTRY\": {\"id\": ..., \"name\": ...}}}");
    }
    const nlohmann::json volumes = doc.value("volumes", nlohmann::json::object());
    std::vector<std::string> ids;
    for (const auto& [entry, v] : volumes.items()) {
        const bool idOk = !v.contains("id") || (v.at("id").is_string() && validId(v.at("id")));
        const bool nameOk =
            !v.contains("name") || (v.at("name").is_string() && !v.at("name").get<std::string>().empty());
        if (!v.is_object() || !idOk || !nameOk) {
            return proto::makeError(
                proto::ErrorCode::BadField,
                where + ": volumes." + entry +
                    ": id must be [a-z0-9_-], 1 to 128 characters, and name a non-empty string");
        }
        if (v.contains("id")) {
            if (std::find(ids.begin(), ids.end(), v.at("id").get<std::string>()) != ids.end()) {
                return proto::makeError(
                    proto::ErrorCode::BadField,
                    where + ": the id " + v.at("id").get<std::string>() + " is given twice");
            }
            ids.push_back(v.at("id"));
        }
    }
    return volumes;
}

}  // namespace

int Catalog::add(std::string id, std::string source, bool listed, std::string name) {
    std::string unique = id;
    for (int n = 2; find(unique); ++n) {
        unique = id + "-" + std::to_string(n);
    }
    const bool named = !name.empty();
    if (!named) {
        name = displayNameFor(source);
    }
    mEntries.push_back({unique, std::move(name), std::move(source), listed, named});
    return static_cast<int>(mEntries.size()) - 1;
}

proto::Result<Catalog> Catalog::list(const std::vector<std::string>& sources, const std::string& catalogDir,
                                     const std::function<void(const std::string&)>& warn) {
    Catalog catalog;
    for (const auto& source : sources) {
        catalog.add(idFor(source, ""), source, false);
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
        auto named = readCatalogFile(catalogDir);
        if (!named) {
            return named.error();
        }
        for (const auto& path : paths) {
            const std::string entry = path.filename().string();
            if (entry.rfind('.', 0) == 0 || entry == CATALOG_FILE) {
                continue;
            }
            if (!looksLikeVolume(path)) {
                if (warn) {
                    warn("catalogue entry " + path.filename().string() +
                         " skipped: not a folder, .nii, .nii.gz, .nrrd or .nhdr");
                }
                continue;
            }
            const nlohmann::json given = named->value(entry, nlohmann::json::object());
            catalog.add(given.value("id", idFor(path.string(), catalogDir)), path.string(), true,
                        given.value("name", ""));
        }
    }
    return catalog;
}

std::optional<int> Catalog::find(const std::string& id) const {
    const auto it = std::ranges::find(mEntries, id, &CatalogEntry::id);
    return it == mEntries.end() ? std::nullopt : std::optional<int>(static_cast<int>(it - mEntries.begin()));
}

}  // namespace slabcast::session
