#pragma once
// Each interactive setting's error measured on the volume being served, not only on the volume the
// bench measured the ladder on. An interactive setting's error depends on what the volume holds: the
// built-in ladder's errors come from the phantom, whose white per-voxel noise is a worst case, and
// a real scan's smoother content loses less at half size. So the server measures: when a session's
// final pair (the accurate setting) is rendered for the very view its last interactive pair showed,
// the two are compared as the client shows them (the interactive images upscaled bilinearly, after
// the interactive encoding's loss), and that mean error updates the setting's estimate for this
// volume.
//
// - The estimate follows the newest measurements (an exponential average), since a reader's next
//   drag looks most like the last one; each measurement is weighted by how much of its image the
//   window left unsaturated. A window that maps nearly every pixel to black or white hides a
//   setting's error (0.11 counts measured there against 1.12 at the next drag's window), so: a
//   measurement whose accurate pair has less than MIN_UNSATURATED_SHARE of its pixels strictly
//   between 0 and the maximum count is no measurement; above that the newest one's weight is
//   q / (q + Q), q its unsaturated share and Q the estimate's (1/2 when they are alike, as before;
//   a measurement at a mostly saturated window moves a good estimate little).
// - A setting not yet measured on the volume gets the ladder's error scaled per knob: by the
//   geometric mean of measured / ladder over the measured steps that move the same knobs (a set of
//   the scale, the plane step, refinement and slice knots); for a step that moves several knobs and
//   has no such neighbour, by the geometric mean of the single knobs' factors; failing both, a scale
//   or plane-step step takes that of every measured scale or plane-step step, and a refined or
//   slice-knot step keeps the ladder's error. The knobs move differently with the content (on the
//   phantom's lung-window drags s1p2 was 1.76 times its ladder error where s2p1 was 1.37), so one
//   factor for all was 28 % low for s1p2; refinement's factor (2.4 on a slab-scroll drag) put a
//   slice-knot step 3.4 times high. Within a refined kind the factor moves with the threshold
//   (2.6 for s2r4 down to 1.5 for s4r48 on one drag), so a refined step takes the factor
//   interpolated in log ladder error between its kind's measured steps on either side of it, or
//   the nearest one's beyond them.
// - Window culling is exact: a culled step loses what the same step without it loses, and culling
//   alone (s1p1w) what step 0 loses; in a lossy encoding either exact step's measured loss stands
//   for both, and no unmeasured step reports less than it (the ladder's errors are of raw pairs).
// - Step 0 (the accurate setting) is exact unless the interactive encoding is lossy; then its
//   interactive pairs are measured like the others', and errors(ladder, true) reports that.
// - A lossy encoding's own loss is also measured directly, on the encoder thread, from the first
//   CODEC_LOSS_SAMPLES pairs sent at each image scale: the pair decoded against itself as rendered
//   (observeCodecLoss). Until a final has measured a step, the step reports at least that: before,
//   a JPEG pair at a quality no final had measured yet reported 0 counts (LinkTest's first drag at
//   5 Mbit/s: quality 40 to 50 at 0.00 counts).
// With nothing measured, the ladder's error.
//
// Not thread-safe: VolumeCalibrations holds one per volume and interactive encoding (lossless, or a JPEG
// quality: a JPEG'd pair's error holds the encoding's loss), under the RenderService's mutex.

#include <optional>
#include <span>
#include <vector>

#include "session/QualityLadder.hpp"
#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::session {

// One comparison of an interactive pair, as shown, with the accurate pair of the same view.
struct PairError {
    double meanAbsCounts = 0;
    // Of the accurate pair's pixels, the share strictly between 0 and the maximum count.
    double unsaturatedShare = 1;
};

class ErrorCalibration {
  public:
    // Below this unsaturated share a comparison says too little to count (see above).
    static constexpr double MIN_UNSATURATED_SHARE = 0.2;

    // A measured error of `step` on this volume (step 0: the interactive encoding's own loss).
    void observe(int step, const PairError& error);
    // The same, at a window that saturates nothing.
    void observe(int step, double meanErrorCounts) { observe(step, PairError{meanErrorCounts, 1.0}); }
    // The measured estimate of `step`, if any.
    std::optional<double> measured(int step) const;
    // How many measurements the estimate of `step` is made of (those that counted).
    int samples(int step) const;
    // Measurements of `step` left out because their window saturated the image.
    int saturated(int step) const;
    // The encoding's own loss on a pair sent at 1/scale of the view's size (decoded against itself
    // as rendered), and how many pairs the estimate holds.
    void observeCodecLoss(int scale, double meanErrorCounts);
    std::optional<double> codecLoss(int scale) const;
    int codecLossSamples(int scale) const;
    static constexpr int CODEC_LOSS_SAMPLES = 3;
    // Every step's error: measured where it has been, the ladder's scaled elsewhere, and no less than
    // the codec's measured loss at the step's scale. Step 0 is 0 unless lossyEncoding (then its
    // measurement, else the codec's loss, 0 until one comes).
    std::vector<double> errors(const QualityLadder& ladder, bool lossyEncoding = false) const;
    // The step an idle worker should measure next (IdleCalibrator): the most
    // accurate step (from 1) of a kind of step (the set of knobs it moves, as above) whose steps
    // have fewer than IDLE_SAMPLES_PER_KIND measurements in all, so that every kind is scaled from
    // its own kind, and from more than one view; and the least accurate step of each refined kind,
    // until it has that many of its own, so that its kind's factor is interpolated between both
    // ends. In rounds: every kind and far end gets one measurement before any gets two. A step
    // whose measurements came at saturating windows MAX_SATURATED_TRIES times is passed over, and
    // so is window culling alone, which is exact. None when every kind the ladder has is measured
    // that often.
    std::optional<int> nextToMeasure(const QualityLadder& ladder) const;
    static constexpr int IDLE_SAMPLES_PER_KIND = 3;
    static constexpr int MAX_SATURATED_TRIES = 4;

  private:
    // An unmeasured refined step's factor (its measured error over the ladder's), from the measured
    // steps of its kind (`knobs`) on either side of it in ladder error.
    std::optional<double> factorAlongThreshold(const std::vector<LadderStep>& steps, std::size_t step,
                                               int knobs) const;
    struct Estimate {
        double meanCounts = 0;
        double unsaturatedShare = 0;  // of the measurements the estimate is made of, averaged alike
        int samples = 0;
        int saturated = 0;
    };
    const Estimate* estimate(int step) const;
    std::vector<Estimate> mSteps;
    std::vector<Estimate> mCodecLoss;  // by the scale a pair is sent at
};

// The mean absolute error, in 8-bit display counts over both eyes, of an interactive pair as the
// client shows it (upscaled bilinearly to the accurate pair's size) against the accurate pair of the
// same view, and the accurate pair's unsaturated share. A mono pair (parallax 0) compares its left
// eye only.
proto::Result<PairError> shownPairError(const payload::StereoPair& interactive,
                                        const payload::StereoPair& accurate, bool mono);

}  // namespace slabcast::session
