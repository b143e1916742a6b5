// Placeholder until the phantom lands: a uniform water cube. (Being replaced in this session.)
#include "volume/ChestPhantom.hpp"

namespace slabcast::volume {

Volume makeChestPhantom(const PhantomOptions& options) {
    Volume v;
    v.dims = options.dims;
    v.spacingMm = options.spacingMm;
    v.hu.assign(v.voxelCount(), 0);
    v.name = "phantom";
    return v;
}

}  // namespace slabcast::volume
