#include "volume/DicomSeriesLoader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <mutex>
#include <system_error>
#include <vector>

#include <gdcmTrace.h>

#include "volume/DicomSlice.hpp"
#include "volume/HuClamp.hpp"
#include "volume/Orientation.hpp"

namespace slabcast::volume {

namespace {

namespace fs = std::filesystem;
using proto::ErrorCode;
using proto::makeError;

// Beyond this the int16 volume would not fit any renderer here (4 GiB).
constexpr std::size_t MAX_VOXELS = std::size_t{1} << 31;
// Consecutive slice gaps may differ by this much (both must be exceeded) before the series is irregular.
constexpr double GAP_TOLERANCE_MM = 0.01;
constexpr double GAP_TOLERANCE_FRACTION = 0.01;
// Same orientation / pixel spacing within a series, allowing for rounding in the decimal strings.
constexpr double ORIENTATION_TOLERANCE = 1e-3;
constexpr double SPACING_TOLERANCE_FRACTION = 1e-3;

std::string mm(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f mm", v);
    return buf;
}

// "series 3 CT axial": enough to tell series apart in a warning, nothing patient-identifying.
std::string describe(const DicomSlice& s) {
    const glm::dvec3 n = glm::abs(s.normal());
    const char* plane = n.z >= n.x && n.z >= n.y ? "axial" : (n.y >= n.x ? "coronal" : "sagittal");
    return "series " + (s.seriesNumber.empty() ? std::string("?") : s.seriesNumber) + " " +
           (s.modality.empty() ? std::string("?") : s.modality) + " " + plane;
}

std::string sizeText(int columns, int rows) {
    return std::to_string(columns) + "x" + std::to_string(rows);
}

struct Loader {
    std::string path;
    const LoadOptions& options;

    void reading(const std::filesystem::path& file) const {
        if (options.reading) {
            options.reading(file.string());
        }
    }
    void progress(double f, const std::string& what) const {
        if (options.progress) {
            options.progress(f, what);
        }
    }
    std::string leaf(const DicomSlice& s) const { return s.file.filename().string(); }

    proto::Result<std::vector<DicomSlice>> scanFolder() const;
    std::vector<DicomSlice> pickSeries(std::vector<DicomSlice> slices) const;
    proto::Result<void> checkConsistent(const std::vector<DicomSlice>& series) const;
    proto::Result<glm::dvec3> sortAndStep(std::vector<DicomSlice>& series) const;
    proto::Result<std::shared_ptr<const Volume>> load() const;
};

proto::Result<std::vector<DicomSlice>> Loader::scanFolder() const {
    std::vector<fs::path> files;
    std::error_code ec;
    for (fs::directory_iterator it(path, ec), end; !ec && it != end; it.increment(ec)) {
        std::error_code typeEc;
        if (it->is_regular_file(typeEc)) {
            files.push_back(it->path());
        }
    }
    if (ec) {
        return makeError(ErrorCode::IoError, path + ": cannot list the folder: " + ec.message());
    }
    // Sorted only so that warnings come out the same every time; slice order comes from positions.
    std::sort(files.begin(), files.end());

    std::vector<DicomSlice> slices;
    std::string firstSkip;
    for (std::size_t n = 0; n < files.size(); ++n) {
        progress(0.1 * static_cast<double>(n) / files.size(),
                 "scanning file " + std::to_string(n + 1) + " of " + std::to_string(files.size()));
        reading(files[n]);
        auto slice = readDicomSliceHeader(files[n]);
        if (slice) {
            slices.push_back(std::move(*slice));
            continue;
        }
        if (slice.error().code != ErrorCode::Unsupported) {
            return slice.error();
        }
        options.warning("skipping " + slice.error().message);
        if (firstSkip.empty()) {
            firstSkip = slice.error().message;
        }
    }
    if (slices.empty()) {
        return makeError(ErrorCode::NotFound,
                         path + ": no DICOM image slices in the folder (" + std::to_string(files.size()) +
                             " files" +
                             (firstSkip.empty() ? std::string() : "; first skipped: " + firstSkip) + ")");
    }
    return slices;
}

// A series is one SeriesInstanceUID and one orientation: scanners often put localizers (another
// orientation) into the same series as the axial stack.
bool sameSeries(const DicomSlice& a, const DicomSlice& b) {
    return a.seriesUid == b.seriesUid && glm::length(a.rowDir - b.rowDir) <= ORIENTATION_TOLERANCE &&
           glm::length(a.colDir - b.colDir) <= ORIENTATION_TOLERANCE;
}

std::vector<DicomSlice> Loader::pickSeries(std::vector<DicomSlice> slices) const {
    std::vector<std::vector<DicomSlice>> groups;
    for (auto& s : slices) {
        auto group = std::find_if(groups.begin(), groups.end(),
                                  [&](const std::vector<DicomSlice>& g) { return sameSeries(g.front(), s); });
        if (group == groups.end()) {
            groups.emplace_back();
            group = groups.end() - 1;
        }
        group->push_back(std::move(s));
    }
    if (groups.size() == 1) {
        return std::move(groups.front());
    }
    // The largest wins; on a tie the first met in file-name order, so the choice is repeatable.
    auto best = groups.begin();
    std::string counts;
    for (auto it = groups.begin(); it != groups.end(); ++it) {
        if (it->size() > best->size()) {
            best = it;
        }
        counts += (counts.empty() ? "" : ", ") + describe(it->front()) + ": " + std::to_string(it->size()) +
                  (it->size() == 1 ? " slice" : " slices");
    }
    options.warning(path + ": the folder holds " + std::to_string(groups.size()) +
                    " series or orientations (" + counts + "); loading the largest, " +
                    describe(best->front()) + " with " + std::to_string(best->size()) + " slices");
    return std::move(*best);
}

proto::Result<void> Loader::checkConsistent(const std::vector<DicomSlice>& series) const {
    const DicomSlice& ref = series.front();
    for (const DicomSlice& s : series) {
        if (s.rows != ref.rows || s.columns != ref.columns) {
            return makeError(ErrorCode::CorruptData,
                             path + ": " + leaf(s) + " is " + sizeText(s.columns, s.rows) + " pixels but " +
                                 leaf(ref) + " is " + sizeText(ref.columns, ref.rows) +
                                 " (slices of one series must have one size)");
        }
        // Orientation already keys the series (pickSeries).
        const glm::dvec2 d = glm::abs(s.pixelSpacingMm - ref.pixelSpacingMm);
        if (d.x > SPACING_TOLERANCE_FRACTION * ref.pixelSpacingMm.x ||
            d.y > SPACING_TOLERANCE_FRACTION * ref.pixelSpacingMm.y) {
            return makeError(ErrorCode::CorruptData,
                             path + ": " + leaf(s) + " has a different PixelSpacing from " + leaf(ref));
        }
    }
    if (!ref.hasPixelSpacing) {
        options.warning(path + ": no PixelSpacing; assuming 1 mm pixels");
    }
    if (ref.modality != "CT") {
        options.warning(path + ": modality is " +
                        (ref.modality.empty() ? std::string("missing") : ref.modality) +
                        ", not CT: the values are loaded as stored (after rescale) and are not HU");
    }
    return {};
}

// Sorts by position along the normal and returns the patient step from one slice to the next.
proto::Result<glm::dvec3> Loader::sortAndStep(std::vector<DicomSlice>& series) const {
    const glm::dvec3 normal = series.front().normal();
    if (series.size() == 1) {
        const double t = series.front().sliceThicknessMm;
        return normal * (t > 0 ? t : 1.0);
    }
    const auto along = [&](const DicomSlice& s) { return glm::dot(s.positionLpsMm, normal); };
    std::stable_sort(series.begin(), series.end(),
                     [&](const DicomSlice& a, const DicomSlice& b) { return along(a) < along(b); });
    double previousGap = 0;
    for (std::size_t n = 1; n < series.size(); ++n) {
        const double gap = along(series[n]) - along(series[n - 1]);
        if (gap < GAP_TOLERANCE_MM) {
            return makeError(ErrorCode::CorruptData,
                             path + ": " + leaf(series[n - 1]) + " and " + leaf(series[n]) +
                                 " are at the same position along the slice normal (" + mm(along(series[n])) +
                                 ")");
        }
        if (n >= 2) {
            const double diff = std::abs(gap - previousGap);
            if (diff > GAP_TOLERANCE_MM && diff > GAP_TOLERANCE_FRACTION * std::min(gap, previousGap)) {
                return makeError(ErrorCode::CorruptData,
                                 path + ": irregular slice spacing: " + leaf(series[n - 2]) + " -> " +
                                     leaf(series[n - 1]) + " is " + mm(previousGap) + " but " +
                                     leaf(series[n - 1]) + " -> " + leaf(series[n]) + " is " + mm(gap) +
                                     " (a missing slice? slabcast does not interpolate)");
            }
        }
        previousGap = gap;
    }
    // The mean step, as a vector: a stack that drifts sideways (gantry tilt) shows up as an oblique
    // k axis and is refused by the canonicalisation.
    return (series.back().positionLpsMm - series.front().positionLpsMm) /
           static_cast<double>(series.size() - 1);
}

proto::Result<std::shared_ptr<const Volume>> Loader::load() const {
    std::vector<DicomSlice> series;
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        auto scanned = scanFolder();
        if (!scanned) {
            return scanned.error();
        }
        series = pickSeries(std::move(*scanned));
    } else {
        reading(path);
        auto slice = readDicomSliceHeader(path);
        if (!slice) {
            return slice.error();
        }
        series.push_back(std::move(*slice));
    }
    if (auto ok = checkConsistent(series); !ok) {
        return ok.error();
    }
    auto step = sortAndStep(series);
    if (!step) {
        return step.error();
    }

    const DicomSlice& first = series.front();
    FileGrid grid;
    grid.dims = {first.columns, first.rows, static_cast<int>(series.size())};
    const std::size_t perSlice = static_cast<std::size_t>(first.columns) * first.rows;
    if (perSlice * series.size() > MAX_VOXELS) {
        return makeError(ErrorCode::TooLarge, path + ": " + std::to_string(perSlice * series.size()) +
                                                  " voxels is over the limit of " +
                                                  std::to_string(MAX_VOXELS));
    }
    // Column index i steps along the row direction by the spacing between columns, PixelSpacing[1].
    grid.stepLpsMm = {first.rowDir * first.pixelSpacingMm.y, first.colDir * first.pixelSpacingMm.x, *step};
    grid.originLpsMm = first.positionLpsMm;
    grid.hu.resize(perSlice * series.size());

    HuClamp clamp;
    const std::string total = std::to_string(series.size());
    for (std::size_t k = 0; k < series.size(); ++k) {
        progress(0.1 + 0.9 * static_cast<double>(k) / series.size(),
                 "reading slice " + std::to_string(k + 1) + " of " + total);
        reading(series[k].file);
        if (auto ok = readDicomSlicePixels(series[k], clamp, grid.hu.data() + k * perSlice); !ok) {
            return ok.error();
        }
    }
    clamp.warnIfClamped(options.warn, path);
    progress(1.0, "read " + total + " slices");

    auto volume = toCanonical(std::move(grid), path);
    if (!volume) {
        return volume.error();
    }
    volume->modality = first.modality.empty() ? "OT" : first.modality;
    volume->name = "Series " + (first.seriesNumber.empty() ? std::string("?") : first.seriesNumber) + " " +
                   volume->modality + " " + std::to_string(volume->dims.x) + "x" +
                   std::to_string(volume->dims.y) + "x" + std::to_string(volume->dims.z);
    return std::shared_ptr<const Volume>(std::make_shared<Volume>(std::move(*volume)));
}

}  // namespace

proto::Result<std::shared_ptr<const Volume>> loadDicomSeriesInProcess(const std::string& path,
                                                                      const LoadOptions& options) {
    // GDCM reports every oddity on stderr; the loader turns what matters into warnings and errors.
    // The switches are process-wide, so they are set once, not raced by concurrent loads.
    static std::once_flag quiet;
    std::call_once(quiet, [] {
        gdcm::Trace::WarningOff();
        gdcm::Trace::ErrorOff();
        gdcm::Trace::DebugOff();
    });
    try {
        return Loader{path, options}.load();
    } catch (const std::bad_alloc&) {
        return makeError(ErrorCode::TooLarge, path + ": out of memory loading the series");
    } catch (const std::exception& e) {
        return makeError(ErrorCode::Internal, path + ": unexpected failure: " + e.what());
    }
}

}  // namespace slabcast::volume
