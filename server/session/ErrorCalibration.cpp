#include "session/ErrorCalibration.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "render/ImageError.hpp"

namespace slabcast::session {

namespace {

// Which knobs a setting moves away from the accurate one, one bit each: the scale, the plane step,
// refinement, slice knots. Each set of bits is its own kind of error: a refined step and a slice-knot
// step at the same scale lose different things (on a slab-scroll drag of the phantom s4r4 was 2.4
// times its ladder error, s1p1k 0.72 times, s1p2 1.07), so one's measurement says little of the
// other's. A refined image is full size (its scale is the grid's), so refinement replaces the scale
// bit. Window culling is no knob here: it is exact, so a culled step loses what the same step without
// it loses, and window culling alone (kind 0) loses only what the accurate step loses.
constexpr int KNOB_KINDS = 16;
constexpr int PLAIN_KNOBS = 1 | 2;  // the scale and the plane step, which every backend has
constexpr int REFINE_KNOB = 4;
int knobsMoved(const render::QualitySetting& s) {
    return (s.scale != 1 && !s.refines() ? 1 : 0) | (s.planeStep != 1 ? 2 : 0) | (s.refines() ? 4 : 0) |
           (s.slicePlanes ? 8 : 0);
}

// exp of the mean of logs; empty: nullopt.
struct GeometricMean {
    double logs = 0;
    int n = 0;
    void add(double ratio) {
        logs += std::log(ratio);
        ++n;
    }
    std::optional<double> value() const { return n > 0 ? std::optional(std::exp(logs / n)) : std::nullopt; }
};

}  // namespace

void ErrorCalibration::observe(int step, const PairError& error) {
    const double m = error.meanAbsCounts;
    const double q = error.unsaturatedShare;
    if (step < 0 || !(m >= 0) || !(q >= 0)) {
        return;  // NaN or negative is no measurement
    }
    if (mSteps.size() <= static_cast<std::size_t>(step)) {
        mSteps.resize(static_cast<std::size_t>(step) + 1);
    }
    Estimate& e = mSteps[static_cast<std::size_t>(step)];
    if (q < MIN_UNSATURATED_SHARE) {
        e.saturated++;
        return;
    }
    const double w = e.samples == 0 ? 1.0 : q / (q + e.unsaturatedShare);
    e.meanCounts = (1 - w) * e.meanCounts + w * m;
    e.unsaturatedShare = (1 - w) * e.unsaturatedShare + w * q;
    e.samples++;
}

const ErrorCalibration::Estimate* ErrorCalibration::estimate(int step) const {
    return step < 0 || static_cast<std::size_t>(step) >= mSteps.size()
               ? nullptr
               : &mSteps[static_cast<std::size_t>(step)];
}

std::optional<double> ErrorCalibration::measured(int step) const {
    const Estimate* e = estimate(step);
    return e && e->samples > 0 ? std::optional(e->meanCounts) : std::nullopt;
}

int ErrorCalibration::samples(int step) const {
    const Estimate* e = estimate(step);
    return e ? e->samples : 0;
}

int ErrorCalibration::saturated(int step) const {
    const Estimate* e = estimate(step);
    return e ? e->saturated : 0;
}

// A refined kind's steps differ by their threshold (and grid), one knob that orders them by
// error, and the factor moves along it: on a slab-scroll drag of the phantom s2r4 measured 2.6
// times its ladder error, s4r8 1.9, s4r16 1.7 and s4r48 1.5, so one factor for the kind (their
// geometric mean) put s4r16 .. s4r48 34 to 48 % high. An unmeasured refined step takes the
// factor interpolated in log ladder error between the measured steps of its kind on either
// side of it (log-linear), or the nearest one's beyond them.
std::optional<double> ErrorCalibration::factorAlongThreshold(const std::vector<LadderStep>& steps,
                                                             std::size_t step, int knobs) const {
    const double at = steps[step].meanErrorCounts;
    std::optional<std::pair<double, double>> below, above;  // (ladder error, factor), nearest
    for (std::size_t j = 1; j < steps.size(); ++j) {
        const auto m = measured(static_cast<int>(j));
        const double ladderError = steps[j].meanErrorCounts;
        if (j == step || !m || !(*m > 0) || !(ladderError > 0) || knobsMoved(steps[j].setting) != knobs) {
            continue;
        }
        if (ladderError <= at && (!below || ladderError > below->first)) {
            below = std::pair(ladderError, *m / ladderError);
        }
        if (ladderError >= at && (!above || ladderError < above->first)) {
            above = std::pair(ladderError, *m / ladderError);
        }
    }
    if (!below || !above) {
        return below ? std::optional(below->second) : above ? std::optional(above->second) : std::nullopt;
    }
    if (above->first <= below->first || !(at > 0)) {
        return below->second;
    }
    const double t = std::log(at / below->first) / std::log(above->first / below->first);
    return std::exp(std::log(below->second) + t * (std::log(above->second) - std::log(below->second)));
}

void ErrorCalibration::observeCodecLoss(int scale, double meanErrorCounts) {
    if (scale < 1 || scale > 64 || !(meanErrorCounts >= 0)) {
        return;
    }
    if (mCodecLoss.size() <= static_cast<std::size_t>(scale)) {
        mCodecLoss.resize(static_cast<std::size_t>(scale) + 1);
    }
    Estimate& e = mCodecLoss[static_cast<std::size_t>(scale)];
    e.samples++;
    e.meanCounts += (meanErrorCounts - e.meanCounts) / e.samples;  // the plain mean of the few
}

std::optional<double> ErrorCalibration::codecLoss(int scale) const {
    if (scale < 1 || static_cast<std::size_t>(scale) >= mCodecLoss.size() ||
        mCodecLoss[static_cast<std::size_t>(scale)].samples == 0) {
        return std::nullopt;
    }
    return mCodecLoss[static_cast<std::size_t>(scale)].meanCounts;
}

int ErrorCalibration::codecLossSamples(int scale) const {
    return scale >= 1 && static_cast<std::size_t>(scale) < mCodecLoss.size()
               ? mCodecLoss[static_cast<std::size_t>(scale)].samples
               : 0;
}

std::vector<double> ErrorCalibration::errors(const QualityLadder& ladder, bool lossyEncoding) const {
    const auto& steps = ladder.steps();
    // How this volume's measured errors compare with the ladder's: per set of knobs moved, and over
    // the scale and plane-step kinds together.
    GeometricMean byKnobs[KNOB_KINDS], plain;
    for (std::size_t i = 1; i < steps.size(); ++i) {
        const auto m = measured(static_cast<int>(i));
        const int knobs = knobsMoved(steps[i].setting);
        if (m && *m > 0 && steps[i].meanErrorCounts > 0 && knobs != 0) {
            byKnobs[knobs].add(*m / steps[i].meanErrorCounts);
            if ((knobs & ~PLAIN_KNOBS) == 0) {
                plain.add(*m / steps[i].meanErrorCounts);
            }
        }
    }
    auto factor = [&](int knobs) {
        if (auto f = byKnobs[knobs].value()) {
            return *f;
        }
        GeometricMean single;  // a step moving several knobs: the factors of each knob alone
        for (int bit : {1, 2, 4, 8}) {
            if ((knobs & bit) && knobs != bit) {
                if (auto f = byKnobs[bit].value()) {
                    single.add(*f);
                }
            }
        }
        if (auto f = single.value()) {
            return *f;
        }
        // The scale and the plane step follow the content alike (s1p2 1.76 and s2p1 1.37 times
        // their ladder errors on the lung-window drags), so either stands in for the other; a
        // refined or slice-knot step with nothing of its kind measured keeps the ladder's error.
        return (knobs & ~PLAIN_KNOBS) == 0 ? plain.value().value_or(1.0) : 1.0;
    };
    // The exact steps (step 0, and window culling alone) lose only what the encoding loses, so
    // in a lossy one each unmeasured exact step reports what another one measured.
    std::optional<double> exactLoss = measured(0);
    for (std::size_t i = 1; i < steps.size() && !exactLoss; ++i) {
        if (knobsMoved(steps[i].setting) == 0) {
            exactLoss = measured(static_cast<int>(i));
        }
    }
    const auto codecAt = [&](std::size_t step) {
        return lossyEncoding ? codecLoss(steps[step].setting.sentScale()).value_or(0.0) : 0.0;
    };
    std::vector<double> out;
    out.reserve(steps.size());
    out.push_back(lossyEncoding ? exactLoss.value_or(codecAt(0)) : 0.0);
    for (std::size_t i = 1; i < steps.size(); ++i) {
        const auto m = measured(static_cast<int>(i));
        const int knobs = knobsMoved(steps[i].setting);
        if (m) {
            out.push_back(*m);
        } else if (knobs == 0) {
            out.push_back(out[0]);  // window culling alone: exact, so the encoding's loss only
        } else {
            const auto refined =
                (knobs & REFINE_KNOB) != 0 ? factorAlongThreshold(steps, i, knobs) : std::nullopt;
            // The ladder's errors are of raw pairs: in a lossy encoding a step loses at least what
            // the encoding loses on an exact one.
            out.push_back(
                std::max({refined.value_or(factor(knobs)) * steps[i].meanErrorCounts, out[0], codecAt(i)}));
        }
    }
    return out;
}

proto::Result<PairError> shownPairError(const payload::StereoPair& interactive,
                                        const payload::StereoPair& accurate, bool mono) {
    std::vector<quality::ImageError> eyes;
    std::size_t pixels = 0, unsaturated = 0;
    for (int eye = 0; eye < (mono ? 1 : 2); ++eye) {
        const payload::GreyImage& reference = eye == 0 ? accurate.left : accurate.right;
        auto e =
            quality::compareToReference(eye == 0 ? interactive.left : interactive.right, reference, false, 1);
        if (!e) {
            return e.error();
        }
        eyes.push_back(*e);
        const uint16_t white = reference.bits == 16 ? 65535 : 255;
        for (uint16_t v : reference.pixels) {
            unsaturated += v != 0 && v != white ? 1 : 0;
        }
        pixels += reference.pixels.size();
    }
    return PairError{quality::combine(eyes).meanAbsCounts,
                     pixels > 0 ? static_cast<double>(unsaturated) / static_cast<double>(pixels) : 0.0};
}

std::optional<int> ErrorCalibration::nextToMeasure(const QualityLadder& ladder) const {
    const auto& steps = ladder.steps();
    // Per kind (knobsMoved): its first step, and for a refined kind of two steps or more its last
    // (least accurate), measured on its own so that the kind's factor is interpolated between both
    // ends (errors()), not carried from one; the kind's other measurements count for its first.
    int first[KNOB_KINDS], farEnd[KNOB_KINDS], kindSamples[KNOB_KINDS] = {};
    std::fill(std::begin(first), std::end(first), -1);
    std::fill(std::begin(farEnd), std::end(farEnd), -1);
    for (std::size_t i = 1; i < steps.size(); ++i) {
        const int kind = knobsMoved(steps[i].setting);
        first[kind] = first[kind] < 0 ? static_cast<int>(i) : first[kind];
        if ((kind & REFINE_KNOB) != 0 && first[kind] != static_cast<int>(i)) {
            farEnd[kind] = static_cast<int>(i);
        }
    }
    for (std::size_t i = 1; i < steps.size(); ++i) {
        const int kind = knobsMoved(steps[i].setting);
        kindSamples[kind] += farEnd[kind] == static_cast<int>(i) ? 0 : samples(static_cast<int>(i));
    }
    // In rounds, so that every kind (and far end) has one measurement before any has two: a reader's
    // first pauses are few.
    for (int round = 1; round <= IDLE_SAMPLES_PER_KIND; ++round) {
        for (std::size_t i = 1; i < steps.size(); ++i) {
            const int step = static_cast<int>(i);
            const int kind = knobsMoved(steps[i].setting);
            const int have = farEnd[kind] == step ? samples(step) : kindSamples[kind];
            if (kind != 0 && have < round && saturated(step) < MAX_SATURATED_TRIES) {
                return step;
            }
        }
    }
    return std::nullopt;
}

}  // namespace slabcast::session
