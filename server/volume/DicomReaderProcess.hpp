#pragma once
// Loads a DICOM series (a folder, or one slice file) in a child process, slabcast-dicom-reader, so
// that GDCM -- built with assertions on in Debian -- can never abort the process that asked. The
// child is spawned (posix_spawn, never a fork of a threaded server), runs the in-process loader
// (DicomSeriesLoader.hpp) and streams its progress, warnings and the volume back over a pipe
// (DicomReaderWire.hpp). A crash, a hang past the time limit or a malformed reply becomes an error
// naming the file the child was reading; the caller and its other volumes stay up.
//
// The executable is options.dicomReader, else $SLABCAST_DICOM_READER, else slabcast-dicom-reader
// next to the running executable, else the one in the build tree (for tests). Any thread may call
// this; concurrent loads run in separate children.

#include <memory>
#include <string>

#include "slabcast/proto/Result.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::volume {

// path: a folder (a series) or one DICOM file. Errors as for loadDicomSeriesInProcess, plus a
// crash, a timeout or a bad reply of the child (each naming the file being read).
proto::Result<std::shared_ptr<const Volume>> loadDicomSeries(const std::string& path,
                                                             const LoadOptions& options);

// Where the reader would be looked for with these options; an error when there is none.
proto::Result<std::string> findDicomReader(const LoadOptions& options);

}  // namespace slabcast::volume
