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
    std::string id;       // [a-z0-9_-]+, unique, derived from the file name ("phantom" for the phantom)
    std::string name;     // display name until the volume is loaded (then the volume's own); the id
    std::string source;   // what volume::loadVolume reads: "phantom...", a file or a DICOM folder; never sent
    bool listed = false;  // found in --catalog (loaded lazily), not named by --volume (loaded at start)
};

class Catalog {
  public:
    // Lists each source ("phantom", "phantom:64x64x16", a file or DICOM folder) and every entry of
    // catalogDir (when not empty) that looks like a volume: a folder (a DICOM series), .nii, .nii.gz,
    // .nrrd or .nhdr; other files are skipped with a warning through `warn`. Nothing is read but the
    // folder's listing; an unreadable catalogDir is an error.
    static proto::Result<Catalog> list(const std::vector<std::string>& sources, const std::string& catalogDir,
                                       const std::function<void(const std::string&)>& warn);

    const std::vector<CatalogEntry>& entries() const { return mEntries; }
    std::optional<int> find(const std::string& id) const;

    // Adds an entry with an id made unique ("-2", "-3" appended); returns its index.
    int add(std::string id, std::string source, bool listed);

  private:
    std::vector<CatalogEntry> mEntries;
};

}  // namespace slabcast::session
