#include "volume/NiftiLoader.hpp"

#include <cstdint>
#include <filesystem>
#include <memory>

#include <nifti1_io.h>

#include "volume/HuClamp.hpp"
#include "volume/Orientation.hpp"

namespace slabcast::volume {

namespace {

struct NiftiImageDeleter {
    void operator()(nifti_image* nim) const { nifti_image_free(nim); }
};
using NiftiImagePtr = std::unique_ptr<nifti_image, NiftiImageDeleter>;

// Millimetres per file unit; unknown units are taken as mm (what every CT writer means).
double mmPerUnit(int xyzUnits) {
    switch (XYZT_TO_SPACE(xyzUnits)) {
        case NIFTI_UNITS_METER:
            return 1000.0;
        case NIFTI_UNITS_MICRON:
            return 0.001;
        default:
            return 1.0;
    }
}

// nifti_image_load zero-fills a file cut short and only prints a warning; this reads the last byte.
bool voxelDataComplete(const nifti_image& nim) {
    if (nim.iname == nullptr) {
        return false;
    }
    znzFile f = znzopen(nim.iname, "rb", nifti_is_gzfile(nim.iname));
    if (znz_isnull(f)) {
        return false;
    }
    const auto last =
        static_cast<znz_off_t>(nim.iname_offset) + static_cast<znz_off_t>(nim.nvox * nim.nbyper) - 1;
    char byte = 0;
    // znzseek returns fseek's 0 or gzseek's new offset; both are >= 0 on success.
    const bool complete = znzseek(f, last, SEEK_SET) >= 0 && znzread(&byte, 1, 1, f) == 1;
    znzclose(f);
    return complete;
}

template <class T>
void convertAs(const void* data, std::size_t n, double slope, double inter, HuClamp& clamp, int16_t* out) {
    clamp.convert(static_cast<const T*>(data), n, slope, inter, out);
}

// False for a datatype that is not a real scalar.
bool convert(int datatype, const void* data, std::size_t n, double slope, double inter, HuClamp& clamp,
             int16_t* out) {
    switch (datatype) {
        case DT_INT8:
            convertAs<int8_t>(data, n, slope, inter, clamp, out);
            return true;
        case DT_UINT8:
            convertAs<uint8_t>(data, n, slope, inter, clamp, out);
            return true;
        case DT_INT16:
            convertAs<int16_t>(data, n, slope, inter, clamp, out);
            return true;
        case DT_UINT16:
            convertAs<uint16_t>(data, n, slope, inter, clamp, out);
            return true;
        case DT_INT32:
            convertAs<int32_t>(data, n, slope, inter, clamp, out);
            return true;
        case DT_UINT32:
            convertAs<uint32_t>(data, n, slope, inter, clamp, out);
            return true;
        case DT_INT64:
            convertAs<int64_t>(data, n, slope, inter, clamp, out);
            return true;
        case DT_UINT64:
            convertAs<uint64_t>(data, n, slope, inter, clamp, out);
            return true;
        case DT_FLOAT32:
            convertAs<float>(data, n, slope, inter, clamp, out);
            return true;
        case DT_FLOAT64:
            convertAs<double>(data, n, slope, inter, clamp, out);
            return true;
        default:
            return false;
    }
}

}  // namespace

proto::Result<std::shared_ptr<const Volume>> loadNifti(const std::string& path, const LoadOptions& options) {
    using proto::ErrorCode;
    using proto::makeError;

    // Header first: a 4-D file would otherwise be read whole only to keep one volume of it.
    NiftiImagePtr nim(nifti_image_read(path.c_str(), 0));
    if (!nim) {
        return makeError(ErrorCode::CorruptData,
                         path + ": not a readable NIfTI-1 file (nifti_image_read failed)");
    }
    const int nx = nim->nx;
    const int ny = nim->dim[0] >= 2 ? nim->ny : 1;
    const int nz = nim->dim[0] >= 3 ? nim->nz : 1;
    if (nim->dim[0] < 1 || nx < 1 || ny < 1 || nz < 1) {
        return makeError(ErrorCode::CorruptData, path + ": NIfTI dimensions " + std::to_string(nim->dim[0]) +
                                                     "-D " + std::to_string(nx) + "x" + std::to_string(ny) +
                                                     "x" + std::to_string(nz) + " hold no voxels");
    }
    if (nim->dim[0] > 3 && nim->nvox > static_cast<std::size_t>(nx) * ny * nz) {
        options.warning(path + ": NIfTI file has " + std::to_string(nim->dim[0]) +
                        " dimensions; using its first volume");
    }
    if (!voxelDataComplete(*nim)) {
        return makeError(ErrorCode::CorruptData,
                         path + ": NIfTI voxel data cut short (the file ends before " +
                             std::to_string(nim->nvox * nim->nbyper) + " bytes of voxels)");
    }
    if (nifti_image_load(nim.get()) != 0 || nim->data == nullptr) {
        return makeError(ErrorCode::CorruptData,
                         path + ": NIfTI voxel data missing or truncated (nifti_image_load failed)");
    }

    FileGrid grid;
    grid.dims = {nx, ny, nz};
    const std::size_t count = static_cast<std::size_t>(nx) * ny * nz;
    grid.hu.resize(count);
    // NIfTI says a slope of 0 means "no scaling".
    const double slope = nim->scl_slope != 0.0f ? nim->scl_slope : 1.0;
    const double inter = nim->scl_slope != 0.0f ? nim->scl_inter : 0.0;
    HuClamp clamp;
    if (!convert(nim->datatype, nim->data, count, slope, inter, clamp, grid.hu.data())) {
        return makeError(ErrorCode::Unsupported, path + ": NIfTI datatype " +
                                                     std::string(nifti_datatype_string(nim->datatype)) +
                                                     " is not a scalar type slabcast reads");
    }
    clamp.warnIfClamped(options.warn, path);

    mat44 m{};
    if (nim->sform_code > 0) {
        m = nim->sto_xyz;
    } else if (nim->qform_code > 0) {
        m = nim->qto_xyz;
    } else {
        options.warning(
            path + ": NIfTI file has neither sform nor qform; using pixdim and assuming RAS voxel order");
        m.m[0][0] = nim->dx;
        m.m[1][1] = nim->dy;
        m.m[2][2] = nim->dz;
        m.m[3][3] = 1.0f;
    }
    // Column a of the 4x4 is one step along voxel axis a in RAS; LPS negates x and y.
    const double unit = mmPerUnit(nim->xyz_units);
    const glm::dvec3 rasToLps{-1.0, -1.0, 1.0};
    for (int a = 0; a < 3; ++a) {
        grid.stepLpsMm[a] = glm::dvec3(m.m[0][a], m.m[1][a], m.m[2][a]) * rasToLps * unit;
    }
    grid.originLpsMm = glm::dvec3(m.m[0][3], m.m[1][3], m.m[2][3]) * rasToLps * unit;
    nim.reset();  // the converted copy is all that is needed now

    auto volume = toCanonical(std::move(grid), path);
    if (!volume) {
        return volume.error();
    }
    volume->name = std::filesystem::path(path).filename().string();
    return std::shared_ptr<const Volume>(std::make_shared<Volume>(std::move(*volume)));
}

}  // namespace slabcast::volume
