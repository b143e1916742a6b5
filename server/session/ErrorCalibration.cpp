#include "session/ErrorCalibration.hpp"

#include <cmath>

#include "quality/ImageError.hpp"

namespace slabcast::session {

void ErrorCalibration::observe(int step, double meanErrorCounts) {
    if (step <= 0 || !(meanErrorCounts >= 0)) {
        return;  // step 0 is the reference itself; NaN or negative is no measurement
    }
    if (mSteps.size() <= static_cast<std::size_t>(step)) {
        mSteps.resize(static_cast<std::size_t>(step) + 1);
    }
    Estimate& e = mSteps[static_cast<std::size_t>(step)];
    e.meanCounts = e.samples == 0 ? meanErrorCounts : 0.5 * e.meanCounts + 0.5 * meanErrorCounts;
    e.samples++;
}

std::optional<double> ErrorCalibration::measured(int step) const {
    if (step < 0 || static_cast<std::size_t>(step) >= mSteps.size() ||
        mSteps[static_cast<std::size_t>(step)].samples == 0) {
        return std::nullopt;
    }
    return mSteps[static_cast<std::size_t>(step)].meanCounts;
}

int ErrorCalibration::samples(int step) const {
    return step < 0 || static_cast<std::size_t>(step) >= mSteps.size()
               ? 0
               : mSteps[static_cast<std::size_t>(step)].samples;
}

std::vector<double> ErrorCalibration::errors(const QualityLadder& ladder) const {
    const auto& steps = ladder.steps();
    // How this volume's measured errors compare with the ladder's: the geometric mean of the ratios.
    double logRatios = 0;
    int ratios = 0;
    for (std::size_t i = 1; i < steps.size(); ++i) {
        const auto m = measured(static_cast<int>(i));
        if (m && *m > 0 && steps[i].meanErrorCounts > 0) {
            logRatios += std::log(*m / steps[i].meanErrorCounts);
            ++ratios;
        }
    }
    const double scale = ratios > 0 ? std::exp(logRatios / ratios) : 1.0;
    std::vector<double> out;
    out.reserve(steps.size());
    for (std::size_t i = 0; i < steps.size(); ++i) {
        out.push_back(i == 0 ? 0.0
                             : measured(static_cast<int>(i)).value_or(scale * steps[i].meanErrorCounts));
    }
    return out;
}

proto::Result<double> shownPairError(const payload::StereoPair& interactive,
                                     const payload::StereoPair& accurate, bool mono) {
    std::vector<quality::ImageError> eyes;
    for (int eye = 0; eye < (mono ? 1 : 2); ++eye) {
        auto e = quality::compareToReference(eye == 0 ? interactive.left : interactive.right,
                                             eye == 0 ? accurate.left : accurate.right, false, 1);
        if (!e) {
            return e.error();
        }
        eyes.push_back(*e);
    }
    return quality::combine(eyes).meanAbsCounts;
}

}  // namespace slabcast::session
