#pragma once
// The volumes a server offers: each loaded once at start-up and shared (read-only) by the renderer
// and every session. Clients name a volume by its id, never by a path. Immutable once built, so any
// thread may read it.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "slabcast/proto/Result.hpp"
#include "volume/Volume.hpp"

namespace slabcast::session {

struct CatalogEntry {
    std::string id;    // [a-z0-9_-]+, unique, derived from the file name ("phantom" for the phantom)
    std::string name;  // display name, no patient identifiers
    std::shared_ptr<const volume::Volume> volume;
};

class Catalog {
  public:
    // Loads each source ("phantom", "phantom:64x64x16", a file or DICOM folder) and every loadable
    // entry of catalogDir (when not empty). An unreadable --volume is an error; an unreadable
    // catalogue entry is skipped with a warning through `warn`.
    static proto::Result<Catalog> load(const std::vector<std::string>& sources, const std::string& catalogDir,
                                       const std::function<void(const std::string&)>& warn);

    const std::vector<CatalogEntry>& entries() const { return mEntries; }
    std::optional<int> find(const std::string& id) const;
    // The hello message's "volumes": id, name, dims, spacing_mm, modality.
    nlohmann::json toJson() const;

    void add(std::string id, std::shared_ptr<const volume::Volume> volume);

  private:
    std::vector<CatalogEntry> mEntries;
};

}  // namespace slabcast::session
