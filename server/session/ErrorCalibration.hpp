#pragma once
// Each interactive setting's error measured on the volume being served, not only on the volume the
// bench measured the ladder on. An interactive setting's error depends on what the volume holds: the
// built-in ladder's errors come from the phantom, whose white per-voxel noise is a worst case, and
// a real scan's smoother content loses less at half size. So the server measures: when a session's
// final pair (the accurate setting) is rendered for the very view its last interactive pair showed,
// the two are compared as the client shows them (the interactive images upscaled bilinearly), and
// that mean error updates the setting's estimate for this volume. The estimate follows the newest
// measurements (an exponential average, weight 1/2), since a reader's next drag looks most like the
// last one. A setting not yet measured on the volume gets the ladder's error scaled by how the
// measured ones compare with theirs (the geometric mean of measured / ladder): the volume's content
// moves every setting's error the same way, more or less (slabcast-bench README: within 15 % for
// four of five settings on the phantom's slab drags). With nothing measured, the ladder's error.
//
// Not thread-safe: RenderService holds one per volume under its mutex.

#include <optional>
#include <span>
#include <vector>

#include "session/QualityLadder.hpp"
#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::session {

class ErrorCalibration {
  public:
    // A measured mean error of `step` on this volume.
    void observe(int step, double meanErrorCounts);
    // The measured estimate of `step`, if any.
    std::optional<double> measured(int step) const;
    // How many measurements the estimate of `step` is made of.
    int samples(int step) const;
    // Every step's error: measured where it has been, the ladder's scaled elsewhere (step 0 is 0).
    std::vector<double> errors(const QualityLadder& ladder) const;

  private:
    struct Estimate {
        double meanCounts = 0;
        int samples = 0;
    };
    std::vector<Estimate> mSteps;
};

// The mean absolute error, in 8-bit display counts over both eyes, of an interactive pair as the
// client shows it (upscaled bilinearly to the accurate pair's size) against the accurate pair of the
// same view. A mono pair (parallax 0) compares its left eye only.
proto::Result<double> shownPairError(const payload::StereoPair& interactive,
                                     const payload::StereoPair& accurate, bool mono);

}  // namespace slabcast::session
