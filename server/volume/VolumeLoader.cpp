// Placeholder until the loaders land: only "phantom". (Being replaced in this session.)
#include "volume/VolumeLoader.hpp"

#include "volume/ChestPhantom.hpp"

namespace slabcast::volume {

proto::Result<std::shared_ptr<const Volume>> loadVolume(const std::string& source, const LoadOptions&) {
    if (source == "phantom") {
        return std::shared_ptr<const Volume>(std::make_shared<Volume>(makeChestPhantom()));
    }
    return proto::makeError(proto::ErrorCode::NotFound, source + ": not a volume slabcast can read");
}

}  // namespace slabcast::volume
