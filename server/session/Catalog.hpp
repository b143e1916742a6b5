#pragma once
// The volumes a server offers: their ids, display names and sources. Listing loads nothing: the
// VolumeStore loads each on its first open (or at start-up), and says what it learned. Clients name a
// volume by its id, never by a path. Immutable once built, so any thread may read it.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "slabcast/proto/Result.hpp"

namespace slabcast::session {

struct CatalogEntry {
    // [a-z0-9_-]+, unique: the phantom's spec ("phantom-64x64x16"), else opaque ("v" and 12 hex digits
    // of a SHA-256 of the name in the catalogue folder, or of the --volume path): never a file name,
    // since ids go into metrics, URLs and logs.
    std::string id;
    std::string name;     // display name (hello only) until the volume is loaded: the file or folder name
    std::string source;   // what volume::loadVolume reads: "phantom...", a file or a DICOM folder; never sent
    bool listed = false;  // found in --catalog (loaded lazily), not named by --volume (loaded at start)
    bool named = false;   // catalog.json gave the name: it stays once the volume is loaded
};

class Catalog {
  public:
    // Lists each source ("phantom", "phantom:64x64x16", a file or DICOM folder) and every entry of
    // catalogDir (when not empty; ids and names from its catalog.json where it has one, an error
    // when that file is malformed) that looks like a volume: a folder (a DICOM series), .nii, .nii.gz,
    // .nrrd or .nhdr; other files are skipped with a warning through `warn`. Nothing is read but the
    // folder's listing; an unreadable catalogDir is an error.
    static proto::Result<Catalog> list(const std::vector<std::string>& sources, const std::string& catalogDir,
                                       const std::function<void(const std::string&)>& warn);

    const std::vector<CatalogEntry>& entries() const { return mEntries; }
    std::optional<int> find(const std::string& id) const;

    // Adds an entry with an id made unique ("-2", "-3" appended) and a display name (empty: the file
    // or folder name); returns its index.
    int add(std::string id, std::string source, bool listed, std::string name = {});

    // In a catalogue folder, the optional file that gives entries their ids and display names:
    // {"volumes": {"ENTRY": {"id": "chest-01", "name": "Chest CT, follow-up"}}} by file or folder name.
    static constexpr const char* CATALOG_FILE = "catalog.json";

  private:
    std::vector<CatalogEntry> mEntries;
};

}  // namespace slabcast::session
