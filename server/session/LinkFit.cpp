#include "session/LinkFit.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace slabcast::session {

namespace {

// Relative JPEG size by quality (libjpeg's tables on smooth medical images; 80 = 1): only for
// qualities not yet measured, which are measured once used.
constexpr std::array<std::pair<int, double>, 10> JPEG_SIZE_CURVE{{{1, 0.15},
                                                                  {30, 0.43},
                                                                  {40, 0.52},
                                                                  {50, 0.60},
                                                                  {60, 0.68},
                                                                  {70, 0.80},
                                                                  {80, 1.00},
                                                                  {85, 1.20},
                                                                  {90, 1.50},
                                                                  {100, 4.00}}};

double relativeSize(int quality) {
    const int q = std::clamp(quality, 1, 100);
    for (std::size_t i = 1; i < JPEG_SIZE_CURVE.size(); ++i) {
        const auto [q1, s1] = JPEG_SIZE_CURVE[i];
        if (q <= q1) {
            const auto [q0, s0] = JPEG_SIZE_CURVE[i - 1];
            return s0 + (s1 - s0) * (q - q0) / static_cast<double>(q1 - q0);
        }
    }
    return JPEG_SIZE_CURVE.back().second;
}

}  // namespace

void PairBytesModel::observe(int quality, int64_t pixels, std::size_t bytes) {
    if (pixels <= 0 || bytes == 0) {
        return;
    }
    const auto [it, added] = mBytes.try_emplace({quality, pixels}, static_cast<double>(bytes));
    if (!added) {
        it->second = 0.7 * it->second + 0.3 * static_cast<double>(bytes);
    }
}

double PairBytesModel::predict(int quality, int64_t pixels) const {
    if (mBytes.empty()) {
        return PRIOR_BYTES_PER_PIXEL * static_cast<double>(pixels) * relativeSize(quality) / relativeSize(85);
    }
    if (const auto it = mBytes.find({quality, pixels}); it != mBytes.end()) {
        return it->second;
    }
    // The nearest quality measured at this size; else at any size, by bytes a pixel (a small image
    // takes more a pixel, so this errs towards smaller pairs).
    const Key* best = nullptr;
    for (const auto& [key, bytes] : mBytes) {
        const bool sameSize = key.second == pixels;
        const bool bestSameSize = best && best->second == pixels;
        if (!best || (sameSize && !bestSameSize) ||
            (sameSize == bestSameSize && std::abs(key.first - quality) < std::abs(best->first - quality))) {
            best = &key;
        }
    }
    return mBytes.at(*best) * relativeSize(quality) / relativeSize(best->first) *
           static_cast<double>(pixels) / static_cast<double>(best->second);
}

LinkFit fitToLink(const QualityLadder& ladder, int step, int jpegQuality, const PairBytesModel& bytes,
                  double bytesPerSecond, double frameMs, int64_t fullPixels) {
    LinkFit out{step, jpegQuality, false};
    const auto& steps = ladder.steps();
    if (bytesPerSecond <= 0 || frameMs <= 0 || step < 0 || step >= static_cast<int>(steps.size())) {
        return out;
    }
    const double budget = LINK_SHARE * bytesPerSecond * frameMs / 1000.0;
    const auto imageScale = [&](int i) { return steps[static_cast<std::size_t>(i)].setting.sentScale(); };
    const auto pixelsAt = [&](int i) { return fullPixels / (int64_t{imageScale(i)} * imageScale(i)); };
    const auto fitsIn = [&](int i, int q, double bytesBudget) {
        return bytes.predict(q, pixelsAt(i)) <= bytesBudget;
    };
    const auto fits = [&](int i, int q) { return fitsIn(i, q, budget); };
    if (fits(step, jpegQuality)) {
        return out;
    }
    // The pick's own size at any quality, at a slower pace (LINK_FULL_SIZE_FRAME_MS) if need be.
    const double paced = LINK_SHARE * bytesPerSecond * std::max(frameMs, LINK_FULL_SIZE_FRAME_MS) / 1000.0;
    for (const double b : {budget, paced}) {
        for (const int q : LINK_JPEG_QUALITIES) {
            const bool usual = q >= LINK_USUAL_MIN_QUALITY || b == paced;
            if (q <= jpegQuality && usual && fitsIn(step, q, b)) {
                return {step, q, true};
            }
        }
    }
    // Then the cheaper steps of a larger scale; failing those, the pick's lowest quality tried.
    const LadderStep& picked = steps[static_cast<std::size_t>(step)];
    int last = step;
    int lastQuality = jpegQuality;
    for (const int q : LINK_JPEG_QUALITIES) {
        lastQuality = q <= jpegQuality && q >= LINK_USUAL_MIN_QUALITY ? q : lastQuality;
    }
    for (int i = step + 1; i < static_cast<int>(steps.size()); ++i) {
        const LadderStep& s = steps[static_cast<std::size_t>(i)];
        if (imageScale(i) <= imageScale(step) || s.relativeCost > picked.relativeCost) {
            continue;
        }
        for (const int q : LINK_JPEG_QUALITIES) {
            if (q > jpegQuality || q < LINK_USUAL_MIN_QUALITY) {
                continue;
            }
            last = i;
            lastQuality = q;
            if (fits(i, q)) {
                return {i, q, true};
            }
        }
    }
    // Nothing fits: the cheapest tried, which is the least late.
    return {last, lastQuality, true};
}

}  // namespace slabcast::session
