#include "volume/NrrdLoader.hpp"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <mutex>

#include <teem/nrrd.h>

#include "volume/HuClamp.hpp"
#include "volume/Orientation.hpp"

namespace slabcast::volume {

namespace {

struct NrrdDeleter {
    void operator()(Nrrd* n) const { nrrdNuke(n); }
};
using NrrdPtr = std::unique_ptr<Nrrd, NrrdDeleter>;

// teem keeps its error text in the "nrrd" biff key until someone takes it.
std::string takeNrrdError() {
    char* err = biffGetDone(NRRD);
    std::string text = err ? err : "unknown error";
    std::free(err);
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) {
        text.pop_back();
    }
    return text;
}

template <class T>
void convertAs(const void* data, std::size_t n, HuClamp& clamp, int16_t* out) {
    clamp.convert(static_cast<const T*>(data), n, 1.0, 0.0, out);
}

bool convert(int type, const void* data, std::size_t n, HuClamp& clamp, int16_t* out) {
    switch (type) {
        case nrrdTypeChar:
            convertAs<signed char>(data, n, clamp, out);
            return true;
        case nrrdTypeUChar:
            convertAs<unsigned char>(data, n, clamp, out);
            return true;
        case nrrdTypeShort:
            convertAs<int16_t>(data, n, clamp, out);
            return true;
        case nrrdTypeUShort:
            convertAs<uint16_t>(data, n, clamp, out);
            return true;
        case nrrdTypeInt:
            convertAs<int32_t>(data, n, clamp, out);
            return true;
        case nrrdTypeUInt:
            convertAs<uint32_t>(data, n, clamp, out);
            return true;
        case nrrdTypeLLong:
            convertAs<int64_t>(data, n, clamp, out);
            return true;
        case nrrdTypeULLong:
            convertAs<uint64_t>(data, n, clamp, out);
            return true;
        case nrrdTypeFloat:
            convertAs<float>(data, n, clamp, out);
            return true;
        case nrrdTypeDouble:
            convertAs<double>(data, n, clamp, out);
            return true;
        default:
            return false;
    }
}

// Multiplies a space vector into LPS, or returns false for a space that is not a patient frame.
bool spaceToLps(int space, glm::dvec3& flip) {
    switch (space) {
        case nrrdSpaceLeftPosteriorSuperior:
        case nrrdSpaceScannerXYZ:  // teem documents it as the same as LPS
            flip = {1, 1, 1};
            return true;
        case nrrdSpaceRightAnteriorSuperior:
            flip = {-1, -1, 1};
            return true;
        case nrrdSpaceLeftAnteriorSuperior:
            flip = {1, -1, 1};
            return true;
        default:
            return false;
    }
}

}  // namespace

proto::Result<std::shared_ptr<const Volume>> loadNrrd(const std::string& path, const LoadOptions& options) {
    using proto::ErrorCode;
    using proto::makeError;

    NrrdPtr nrrd(nrrdNew());
    {
        // teem keeps its error messages (biff) in process-wide state: one load at a time.
        static std::mutex teemMutex;
        std::lock_guard<std::mutex> lock(teemMutex);
        if (nrrdLoad(nrrd.get(), path.c_str(), nullptr) != 0) {
            return makeError(ErrorCode::CorruptData, path + ": nrrdLoad: " + takeNrrdError());
        }
    }
    const unsigned dim = nrrd->dim;
    if (dim < 2 || dim > 3) {
        return makeError(ErrorCode::Unsupported, path + ": NRRD has " + std::to_string(dim) +
                                                     " axes; slabcast reads 2-D or 3-D scalar volumes");
    }
    FileGrid grid;
    grid.dims = {1, 1, 1};
    for (unsigned a = 0; a < dim; ++a) {
        grid.dims[static_cast<int>(a)] = static_cast<int>(nrrd->axis[a].size);
    }
    const std::size_t count = static_cast<std::size_t>(grid.dims.x) * grid.dims.y * grid.dims.z;
    if (count == 0 || count != nrrdElementNumber(nrrd.get())) {
        return makeError(ErrorCode::CorruptData, path + ": NRRD sizes hold no voxels");
    }
    grid.hu.resize(count);
    HuClamp clamp;
    if (!convert(nrrd->type, nrrd->data, count, clamp, grid.hu.data())) {
        return makeError(ErrorCode::Unsupported, path + ": NRRD type " +
                                                     std::string(airEnumStr(nrrdType, nrrd->type)) +
                                                     " is not a scalar type slabcast reads");
    }
    clamp.warnIfClamped(options.warn, path);

    if (nrrd->spaceDim == 3) {
        glm::dvec3 flip{1.0};
        if (!spaceToLps(nrrd->space, flip)) {
            const std::string spaceName =
                nrrd->space != nrrdSpaceUnknown ? airEnumStr(nrrdSpace, nrrd->space) : "without a name";
            return makeError(ErrorCode::Unsupported, path + ": NRRD space " + spaceName +
                                                         " is not a patient frame (LPS, RAS or LAS)");
        }
        for (unsigned a = 0; a < dim; ++a) {
            const double* d = nrrd->axis[a].spaceDirection;
            grid.stepLpsMm[a] = glm::dvec3(d[0], d[1], d[2]) * flip;
        }
        const double* o = nrrd->spaceOrigin;
        if (std::isfinite(o[0]) && std::isfinite(o[1]) && std::isfinite(o[2])) {
            grid.originLpsMm = glm::dvec3(o[0], o[1], o[2]) * flip;
        }
    } else if (nrrd->spaceDim == 0) {
        options.warning(path + ": NRRD has no space; using its spacings and assuming LPS voxel order");
        for (unsigned a = 0; a < dim; ++a) {
            const double s = nrrd->axis[a].spacing;
            grid.stepLpsMm[a][static_cast<int>(a)] = std::isfinite(s) && s != 0 ? std::abs(s) : 1.0;
        }
    } else {
        return makeError(ErrorCode::Unsupported,
                         path + ": NRRD space has " + std::to_string(nrrd->spaceDim) + " dimensions, not 3");
    }
    if (dim == 2) {
        // One slice: its normal, 1 mm, completes the frame.
        grid.stepLpsMm[2] = glm::normalize(glm::cross(grid.stepLpsMm[0], grid.stepLpsMm[1]));
    }
    nrrd.reset();

    auto volume = toCanonical(std::move(grid), path);
    if (!volume) {
        return volume.error();
    }
    volume->name = std::filesystem::path(path).filename().string();
    return std::shared_ptr<const Volume>(std::make_shared<Volume>(std::move(*volume)));
}

}  // namespace slabcast::volume
