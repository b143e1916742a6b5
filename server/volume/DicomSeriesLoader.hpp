#pragma once
// DICOM through GDCM: a folder holding one CT series (one file per slice), or a single slice file.
//
// What it does, and what it refuses (errors name the file; nothing patient-identifying is read out):
// - Every regular file directly in the folder is tried (no subfolders). Files that are not DICOM,
//   and DICOM files that are not greyscale single-frame image slices (a DICOMDIR, no
//   ImagePositionPatient/ImageOrientationPatient, colour, multi-frame), are skipped with a warning.
//   No usable slice at all is an error. A DICOM file cut short anywhere (header or pixel data) is an
//   error naming it: skipping it could silently drop a slice.
// - A series is one SeriesInstanceUID and one ImageOrientationPatient (localizers often share the
//   UID). Several in one folder: the one with most slices is loaded, with a warning giving every
//   series' slice count.
// - Slices are ordered by their position along the slice normal (ImagePositionPatient dotted with
//   the cross product of the ImageOrientationPatient rows), never by file name or InstanceNumber; the
//   slice spacing comes from those positions, not SliceThickness.
// - Irregular spacing (two consecutive gaps differing by more than 1 % and 0.01 mm, e.g. a missing
//   slice) is an error naming the three files and both gaps: no repair, because interpolating a
//   missing slice would show the reader data that was never acquired.
// - Slices of the chosen series with a different size (Rows/Columns) or pixel spacing, two slices
//   at the same position, missing or undecodable pixel data: errors.
// - Rescale slope/intercept are applied per slice; signed and unsigned storage and BitsStored/HighBit
//   are honoured. A modality other than CT is loaded with a warning (its values are not HU).
// - The volume is named "Series <SeriesNumber> <Modality> <NXxNYxNZ>".
// Progress: options.progress is called once per file scanned and once per slice read;
// options.reading before each file is handed to GDCM.

#include <memory>
#include <string>

#include "slabcast/proto/Result.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::volume {

// path: a folder (a series) or one DICOM file (a one-slice volume). Runs GDCM in this process, so a
// file DicomFileCheck cannot vouch for may abort it: only slabcast-dicom-reader (the child process)
// and the fuzz targets call this; everything else uses loadDicomSeries (DicomReaderProcess.hpp).
proto::Result<std::shared_ptr<const Volume>> loadDicomSeriesInProcess(const std::string& path,
                                                                      const LoadOptions& options);

}  // namespace slabcast::volume
