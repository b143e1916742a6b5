#pragma once
// NRRD (.nrrd, or a .nhdr header with detached data) through teem's nrrd library, which handles the
// raw and gzip encodings (and the others teem was built with). Orientation comes from "space" and
// "space directions" / "space origin"; left-posterior-superior, right-anterior-superior and
// left-anterior-superior spaces are turned into LPS. A file with no space at all uses its per-axis
// "spacings" (with a warning) and is taken to be in LPS order already.

#include <memory>
#include <string>

#include "slabcast/proto/Result.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::volume {

proto::Result<std::shared_ptr<const Volume>> loadNrrd(const std::string& path, const LoadOptions& options);

}  // namespace slabcast::volume
