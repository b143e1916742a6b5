#include "session/QualityLadder.hpp"

#include <algorithm>

#include <nlohmann/json.hpp>

namespace slabcast::session {

QualityLadder QualityLadder::builtIn() {
    QualityLadder l;
    // slabcast-bench quality --seconds 0.4 (server/app-bench/README.md, "The quality table";
    // results/quality.csv, one run of every setting, 2026-12-22): the phantom 512x512x100, 512x512
    // per eye, mip, the lung, mediastinum and bone windows, N = 9 and 45, straight and rotated, gl
    // on llvmpipe. relativeCost is 1 / the bench's speedup, the geometric mean over the four
    // geometries of the accurate setting's ms over this one's; the errors are over every pixel of
    // both eyes of all 12 views (the cpu backend's are the same to 0.001 count). The raw 8-bit scale
    // and plane-step settings, the ones every backend renders as measured, most accurate first.
    // s2p1 and s2p4 are just off gl's front (gl/half's s2p1 and gl/nearest's s2p2 beat them) but
    // stay: a ladder of the default filter's own settings.
    l.mSteps = {
        {{1, 1}, 1.000, 0.000, 1, 88.6},   {{1, 2}, 0.629, 1.135, 204, 35.1},
        {{2, 1}, 0.266, 2.314, 158, 31.5}, {{2, 2}, 0.171, 2.566, 162, 30.7},
        {{2, 3}, 0.130, 3.487, 178, 28.3}, {{2, 4}, 0.110, 4.127, 220, 26.4},
        {{4, 1}, 0.079, 4.168, 183, 27.1}, {{4, 2}, 0.053, 4.314, 183, 26.9},
        {{4, 3}, 0.041, 4.902, 190, 25.9}, {{4, 4}, 0.035, 5.435, 212, 24.9},
    };
    return l;
}

QualityLadder QualityLadder::builtIn(std::string_view backend) {
    if (backend != "cpu") {
        return builtIn();
    }
    QualityLadder l;
    // The same run's cpu rows: every raw 8-bit setting on the cpu front, by mean error, with costs
    // as above. s1p1w is as exact as s1p1 and cheaper. The refined steps run from 51 dB (s2r4) to
    // 42 dB (s4r16) at 0.69 to 0.44 of the accurate cost; the refined knot steps (knots where the
    // rays drift at most 1.3 voxels between slices: the straight views; planes in the rotated ones)
    // from 43 dB (s2r8k) to 38.5 dB (s4r24k) at 0.45 to 0.29, s4r14k at 0.325 and 40.3 dB. They
    // took the places of s4r24 .. s4r48, which they beat in both error and cost. One step is off
    // the front: s2p1 (s2p1w is as accurate and cheaper). It stays because it is the half-size
    // setting a reader asks for as a fixed interactive_scale, whose pairs then name their step and
    // report its measured error; the picker never chooses it, since a step before it is cheaper.
    // (QualitySetting: {scale, planeStep, refineCounts, slicePlanes, windowCulled}.)
    l.mSteps = {
        {{1, 1}, 1.000, 0.000, 1, 88.6},
        {{1, 1, 0, false, true}, 0.901, 0.000, 1, 88.6},
        {{2, 1, 4}, 0.692, 0.196, 101, 50.9},
        {{4, 1, 4}, 0.540, 0.254, 132, 46.0},
        {{4, 1, 8}, 0.476, 0.360, 132, 44.4},
        {{2, 1, 8, true}, 0.452, 0.530, 101, 42.8},
        {{4, 1, 16}, 0.435, 0.541, 132, 41.9},
        {{4, 1, 8, true}, 0.351, 0.594, 132, 41.3},
        {{4, 1, 12, true}, 0.333, 0.669, 132, 40.6},
        {{4, 1, 14, true}, 0.325, 0.708, 132, 40.3},
        {{4, 1, 16, true}, 0.316, 0.756, 132, 39.9},
        {{4, 1, 24, true}, 0.291, 0.958, 132, 38.5},
        {{2, 1}, 0.302, 2.314, 158, 31.5},
        {{2, 1, 0, false, true}, 0.289, 2.314, 158, 31.5},
        {{2, 1, 0, true}, 0.223, 2.345, 158, 31.5},
        {{2, 2}, 0.180, 2.566, 162, 30.7},
        {{2, 3}, 0.133, 3.487, 178, 28.3},
        {{2, 4}, 0.108, 4.127, 220, 26.4},
        {{4, 1}, 0.099, 4.168, 183, 27.1},
        {{4, 2}, 0.064, 4.314, 183, 26.9},
        {{4, 3}, 0.048, 4.902, 190, 25.9},
        {{4, 4}, 0.038, 5.435, 212, 24.9},
    };
    return l;
}

proto::Result<QualityLadder> QualityLadder::fromBenchJson(const nlohmann::json& q,
                                                          const std::string& backend) {
    QualityLadder l;
    try {
        for (const auto& row : q.at("settings")) {
            if (row.at("variant") != backend || row.at("encoding") != "raw" || row.at("bits") != 8) {
                continue;
            }
            // refine_counts, slice_knots and window_cull: the cpu backend's own rows (only its variant
            // has them).
            const render::QualitySetting s{row.at("scale").get<int>(), row.at("plane_step").get<int>(),
                                           row.value("refine_counts", 0), row.value("slice_knots", false),
                                           row.value("window_cull", false)};
            if (!s.accurate() && !row.at("on_front").get<bool>()) {
                continue;
            }
            const auto& e = row.at("error");
            const double speedup = row.at("speedup").get<double>();
            l.mSteps.push_back({s, speedup > 0 ? 1.0 / speedup : 1.0, e.at("mean_abs_counts").get<double>(),
                                e.at("max_counts").get<double>(), e.at("psnr_db").get<double>()});
        }
    } catch (const nlohmann::json::exception& e) {
        return proto::makeError(proto::ErrorCode::BadField, std::string("quality ladder: ") + e.what());
    }
    std::stable_sort(l.mSteps.begin(), l.mSteps.end(), [](const LadderStep& a, const LadderStep& b) {
        if (a.setting.accurate() != b.setting.accurate()) {
            return a.setting.accurate();
        }
        return a.meanErrorCounts < b.meanErrorCounts;
    });
    if (l.mSteps.size() > MAX_STEPS) {
        return proto::makeError(proto::ErrorCode::BadField,
                                "quality ladder: " + std::to_string(l.mSteps.size()) +
                                    " settings on the front of '" + backend + "', more than the " +
                                    std::to_string(MAX_STEPS) + " a ladder holds");
    }
    if (l.mSteps.empty() || !l.mSteps.front().setting.accurate()) {
        return proto::makeError(proto::ErrorCode::BadField,
                                "quality ladder: no accurate raw 8-bit setting of variant '" + backend + "'");
    }
    return l;
}

std::optional<int> QualityLadder::find(const render::QualitySetting& s) const {
    const auto it = std::ranges::find(mSteps, s, &LadderStep::setting);
    return it == mSteps.end() ? std::nullopt : std::optional<int>(static_cast<int>(it - mSteps.begin()));
}

nlohmann::json QualityLadder::toJson() const {
    nlohmann::json out = nlohmann::json::array();
    for (const LadderStep& s : mSteps) {
        out.push_back({{"setting", render::name(s.setting)},
                       {"scale", s.setting.scale},
                       {"plane_step", s.setting.planeStep},
                       {"refine_counts", s.setting.refineCounts},
                       {"slice_knots", s.setting.slicePlanes},
                       {"window_cull", s.setting.windowCulled},
                       {"relative_cost", s.relativeCost},
                       {"mean_error_counts", s.meanErrorCounts},
                       {"max_error_counts", s.maxErrorCounts},
                       {"psnr_db", s.psnrDb}});
    }
    return out;
}

int InteractiveQuality::pick(const QualityLadder& ladder, const Target& target,
                             std::span<const double> errorCounts) const {
    const auto& steps = ladder.steps();
    const int n = static_cast<int>(steps.size());
    auto errorOf = [&](int i) {
        const auto k = static_cast<std::size_t>(i);
        return k < errorCounts.size() ? errorCounts[k] : steps[k].meanErrorCounts;
    };
    auto withinBudget = [&](int i) { return !target.maxErrorCounts || errorOf(i) <= *target.maxErrorCounts; };
    // The cheapest step within the budget (steps run from accurate to cheap; the accurate one always fits).
    int cheapest = 0;
    for (int i = 0; i < n; ++i) {
        if (withinBudget(i) && steps[static_cast<std::size_t>(i)].relativeCost <=
                                   steps[static_cast<std::size_t>(cheapest)].relativeCost) {
            cheapest = i;
        }
    }
    if (!target.frameMs) {
        return cheapest;
    }
    if (mAccurateMs <= 0) {
        return cheapest;  // nothing measured yet: start cheap, so the first pairs come soon
    }
    for (int i = 0; i < n; ++i) {
        if (withinBudget(i) &&
            mAccurateMs * steps[static_cast<std::size_t>(i)].relativeCost <= *target.frameMs) {
            // Of the steps as accurate as this one, by the bench and on this volume, the cheapest:
            // the cpu's window-culled s1p1w is exact, so where the accurate step meets the time it
            // does too, for less.
            auto at = [&](int k) -> const LadderStep& { return steps[static_cast<std::size_t>(k)]; };
            int best = i;
            for (int j = i + 1;
                 j < n && at(j).meanErrorCounts <= at(i).meanErrorCounts && errorOf(j) <= errorOf(i); ++j) {
                if (at(j).relativeCost < at(best).relativeCost) {
                    best = j;
                }
            }
            return best;
        }
    }
    return cheapest;
}

void InteractiveQuality::observe(const QualityLadder& ladder, int step, double ms) {
    if (step < 0 || step >= static_cast<int>(ladder.steps().size()) || ms <= 0) {
        return;
    }
    const double accurate = ms / ladder.steps()[static_cast<std::size_t>(step)].relativeCost;
    // Smoothed, but quick to follow: a slab made thicker doubles the cost at once.
    mAccurateMs = mAccurateMs <= 0 ? accurate : 0.5 * mAccurateMs + 0.5 * accurate;
}

}  // namespace slabcast::session
