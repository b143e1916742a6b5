#pragma once
// NIfTI and NRRD writers for the loader tests. NIfTI goes through nifticlib (so .nii.gz is real
// gzip); NRRD headers are written by hand, so the tests pin the format itself, not teem's writer.

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include <nifti1_io.h>
#include <zlib.h>

#include "VolumeTestSupport.hpp"

namespace slabcast::volume::test {

enum class NiftiTransform { Sform, Qform, None };

struct NiftiSpec {
    NiftiTransform transform = NiftiTransform::Sform;
    int datatype = DT_INT16;  // DT_INT16 stores HU; DT_UINT16 stores HU + 1024 with scl_inter -1024
};

// The grid's LPS steps become NIfTI's RAS affine (x and y negated).
inline void writeNifti(const std::string& path, const FileGrid& g, const NiftiSpec& spec = {}) {
    const int dims[8] = {3, g.dims.x, g.dims.y, g.dims.z, 1, 1, 1, 1};
    nifti_image* nim = nifti_make_new_nim(dims, spec.datatype, 1);
    if (spec.datatype == DT_UINT16) {
        auto* d = static_cast<uint16_t*>(nim->data);
        for (std::size_t n = 0; n < g.hu.size(); ++n) {
            d[n] = static_cast<uint16_t>(g.hu[n] + 1024);
        }
        nim->scl_slope = 1.0f;
        nim->scl_inter = -1024.0f;
    } else {
        std::memcpy(nim->data, g.hu.data(), g.hu.size() * sizeof(int16_t));
    }
    mat44 m{};
    for (int a = 0; a < 3; ++a) {
        m.m[0][a] = static_cast<float>(-g.stepLpsMm[a].x);
        m.m[1][a] = static_cast<float>(-g.stepLpsMm[a].y);
        m.m[2][a] = static_cast<float>(g.stepLpsMm[a].z);
    }
    m.m[0][3] = static_cast<float>(-g.originLpsMm.x);
    m.m[1][3] = static_cast<float>(-g.originLpsMm.y);
    m.m[2][3] = static_cast<float>(g.originLpsMm.z);
    m.m[3][3] = 1.0f;
    nim->dx = nim->pixdim[1] = static_cast<float>(glm::length(g.stepLpsMm[0]));
    nim->dy = nim->pixdim[2] = static_cast<float>(glm::length(g.stepLpsMm[1]));
    nim->dz = nim->pixdim[3] = static_cast<float>(glm::length(g.stepLpsMm[2]));
    nim->xyz_units = NIFTI_UNITS_MM;
    nim->sform_code = nim->qform_code = 0;
    if (spec.transform == NiftiTransform::Sform) {
        nim->sform_code = NIFTI_XFORM_SCANNER_ANAT;
        nim->sto_xyz = m;
        nim->sto_ijk = nifti_mat44_inverse(m);
    } else if (spec.transform == NiftiTransform::Qform) {
        nim->qform_code = NIFTI_XFORM_SCANNER_ANAT;
        nifti_mat44_to_quatern(m, &nim->quatern_b, &nim->quatern_c, &nim->quatern_d, &nim->qoffset_x,
                               &nim->qoffset_y, &nim->qoffset_z, &nim->dx, &nim->dy, &nim->dz, &nim->qfac);
        nim->pixdim[0] = nim->qfac;
        nim->qto_xyz =
            nifti_quatern_to_mat44(nim->quatern_b, nim->quatern_c, nim->quatern_d, nim->qoffset_x,
                                   nim->qoffset_y, nim->qoffset_z, nim->dx, nim->dy, nim->dz, nim->qfac);
        nim->qto_ijk = nifti_mat44_inverse(nim->qto_xyz);
    }
    nim->nifti_type = NIFTI_FTYPE_NIFTI1_1;
    if (nifti_set_filenames(nim, path.c_str(), 0, 1) != 0) {
        nifti_image_free(nim);
        throw std::runtime_error("nifti_set_filenames failed for " + path);
    }
    nifti_image_write(nim);
    nifti_image_free(nim);
}

enum class NrrdEncoding { Raw, Gzip };

struct NrrdSpec {
    std::string space = "left-posterior-superior";  // or right-anterior-superior, left-anterior-superior
    NrrdEncoding encoding = NrrdEncoding::Raw;
    bool detached = false;  // .nhdr with the data in a separate file next to it
    bool withSpace = true;  // false: only "spacings", no orientation
};

inline std::string nrrdVector(glm::dvec3 v) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%.10g,%.10g,%.10g)", v.x, v.y, v.z);
    return buf;
}

inline void writeCompressed(const std::string& path, const void* data, std::size_t n) {
    gzFile f = gzopen(path.c_str(), "ab");
    if (f == nullptr || gzwrite(f, data, static_cast<unsigned>(n)) != static_cast<int>(n)) {
        throw std::runtime_error("gzwrite failed for " + path);
    }
    gzclose(f);
}

inline void writeNrrd(const std::string& path, const FileGrid& g, const NrrdSpec& spec = {}) {
    glm::dvec3 flip{1, 1, 1};
    if (spec.space == "right-anterior-superior") {
        flip = {-1, -1, 1};
    } else if (spec.space == "left-anterior-superior") {
        flip = {1, -1, 1};
    }
    const std::string dataName = std::filesystem::path(path).stem().string() +
                                 (spec.encoding == NrrdEncoding::Gzip ? ".raw.gz" : ".raw");
    const std::string dataPath = (std::filesystem::path(path).parent_path() / dataName).string();
    {
        std::ofstream h(path, std::ios::binary);
        h << "NRRD0004\n# written by slabcast's loader tests\ntype: short\ndimension: 3\n";
        h << "sizes: " << g.dims.x << " " << g.dims.y << " " << g.dims.z << "\n";
        if (spec.withSpace) {
            h << "space: " << spec.space << "\n";
            h << "space directions: " << nrrdVector(g.stepLpsMm[0] * flip) << " "
              << nrrdVector(g.stepLpsMm[1] * flip) << " " << nrrdVector(g.stepLpsMm[2] * flip) << "\n";
            h << "space origin: " << nrrdVector(g.originLpsMm * flip) << "\n";
        } else {
            h << "spacings: " << glm::length(g.stepLpsMm[0]) << " " << glm::length(g.stepLpsMm[1]) << " "
              << glm::length(g.stepLpsMm[2]) << "\n";
        }
        h << "kinds: domain domain domain\nendian: little\n";
        h << "encoding: " << (spec.encoding == NrrdEncoding::Gzip ? "gzip" : "raw") << "\n";
        if (spec.detached) {
            h << "data file: " << dataName << "\n";
        }
        h << "\n";
    }
    const std::string target = spec.detached ? dataPath : path;
    const std::size_t bytes = g.hu.size() * sizeof(int16_t);
    if (spec.detached) {
        std::filesystem::remove(dataPath);
    }
    if (spec.encoding == NrrdEncoding::Gzip) {
        writeCompressed(target, g.hu.data(), bytes);
    } else {
        std::ofstream(target, std::ios::binary | std::ios::app)
            .write(reinterpret_cast<const char*>(g.hu.data()), static_cast<std::streamsize>(bytes));
    }
}

}  // namespace slabcast::volume::test
