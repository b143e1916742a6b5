#pragma once
// NIfTI-1 (.nii, .nii.gz) through nifticlib's niftiio. The voxel-to-patient transform comes from the
// sform when sform_code > 0, else the qform when qform_code > 0, else pixdim alone (with a warning:
// such a file has no orientation, it is read as if already in RAS order). NIfTI's world is RAS; it is
// turned into LPS and the voxels into the canonical order (Orientation.hpp). scl_slope/scl_inter are
// applied. A 4-D file gives its first volume, with a warning.

#include <memory>
#include <string>

#include "slabcast/proto/Result.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::volume {

proto::Result<std::shared_ptr<const Volume>> loadNifti(const std::string& path, const LoadOptions& options);

}  // namespace slabcast::volume
