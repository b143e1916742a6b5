#pragma once
// The measured front the server chooses interactive pairs from: quality settings
// (render/QualitySetting.hpp) ordered from the most accurate to the cheapest, each with what
// slabcast-bench quality measured for it -- its mean and max error against the float64 reference
// and its cost relative to the accurate setting. The built-in ladders, one for the cpu backend and
// one for the others, hold the measurements written down in server/app-bench/README.md;
// `--quality-ladder FILE` reads another from a quality.json that slabcast-bench wrote on the
// serving machine.
//
// Per session, InteractiveQuality picks a step for each interactive pair: with a frame-time target
// (interactive_target_ms), the most accurate step whose predicted render time meets it (of equally
// accurate steps, the cheapest: s1p1w before s1p1); with an error budget (max_error_counts), the
// cheapest step within it (the budget says what the reader accepts, so it buys speed); with both,
// the most accurate step that meets the time among those within the budget (the cheapest within
// the budget when none does). The prediction adapts to the render times
// this session measures, as VTK's desired update rate does: each interactive render at step i taking
// t ms says the accurate cast of this view costs t / cost_i, smoothed over renders. Final pairs always
// use step 0, the accurate setting.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "render/QualitySetting.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::session {

struct LadderStep {
    render::QualitySetting setting;
    double relativeCost = 1;     // ms of this step / ms of the accurate setting (measured)
    double meanErrorCounts = 0;  // mean absolute error, 8-bit display counts (measured)
    double maxErrorCounts = 0;
    double psnrDb = 99;
};

class QualityLadder {
  public:
    // At most this many steps: the pair header's setting is one byte (255: not on the ladder), and
    // stats and /metrics keep a count per step (ServerMetrics::MAX_LADDER_STEPS).
    static constexpr std::size_t MAX_STEPS = 31;

    // The measured defaults for any backend: the scale and plane-step settings, which every backend
    // renders as the bench measured them. Step 0 is the accurate setting.
    static QualityLadder builtIn();
    // The measured defaults for `backend`: for "cpu", its own front, with the refined, slice-knot and
    // window-culled settings only it renders (gl renders those accurately, at the accurate cost, so a
    // ladder that predicted their cost would mislead the choice); for any other, builtIn().
    static QualityLadder builtIn(std::string_view backend);
    // From slabcast-bench quality's quality.json: the primary variant of `backend` ("cpu" or "gl"),
    // raw 8-bit settings on its front, ordered by error. Step 0 is always the accurate setting; a
    // front of more than MAX_STEPS is refused.
    static proto::Result<QualityLadder> fromBenchJson(const nlohmann::json& quality,
                                                      const std::string& backend);

    const std::vector<LadderStep>& steps() const { return mSteps; }
    // The step whose setting is `s`, if the ladder has it.
    std::optional<int> find(const render::QualitySetting& s) const;
    // For hello: [{setting, scale, plane_step, relative_cost, mean_error_counts, max_error_counts, psnr_db}].
    nlohmann::json toJson() const;

  private:
    std::vector<LadderStep> mSteps;
};

// One session's adaptive state. Not thread-safe (SessionSlots holds it, under the RenderService's mutex).
class InteractiveQuality {
  public:
    struct Target {
        std::optional<double> frameMs;         // interactive_target_ms
        std::optional<double> maxErrorCounts;  // max_error_counts
        bool any() const { return frameMs || maxErrorCounts; }
    };

    // The step for the next interactive pair. errorCounts, when given, holds each step's error as
    // measured on the session's volume (ErrorCalibration::errors); else the ladder's errors decide.
    int pick(const QualityLadder& ladder, const Target& target,
             std::span<const double> errorCounts = {}) const;
    // A render at `step` took `ms`.
    void observe(const QualityLadder& ladder, int step, double ms);
    // Before this session has measured anything: start from another's estimate of the accurate ms.
    void seed(double accurateMs) {
        if (mAccurateMs <= 0 && accurateMs > 0) {
            mAccurateMs = accurateMs;
        }
    }
    // The accurate cast's predicted ms for this session's views; 0 before any render.
    double accurateMsEstimate() const { return mAccurateMs; }

  private:
    double mAccurateMs = 0;
};

}  // namespace slabcast::session
