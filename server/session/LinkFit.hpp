#pragma once
// Interactive pairs that fit the session's link (congestion control, issue 24): from the bytes its
// JPEG pairs measured, the quality and ladder step whose pair the link delivers within the frame
// time. PairBytesModel keeps the measured bytes of each JPEG quality and image size (smoothed); one
// not yet measured is predicted from the nearest measured quality (of the same size if any) by the
// usual JPEG size curve (JPEG_SIZE_CURVE) and the pixel ratio, then measured once used; before any
// is measured, from a prior of bytes a pixel (PRIOR_BYTES_PER_PIXEL). fitToLink keeps the
// adaptive pick's step and the session's jpeg_quality when they fit, else lowers the quality first (the pair
// stays full size), then takes the ladder's cheaper steps of a smaller image (a larger scale, not refined).
// Final pairs are never chosen here: they are the accurate, lossless ones whatever the link.
//
// Plain data and arithmetic, not thread-safe: SessionSlots holds one per session under the
// RenderService's mutex.

#include <cstddef>
#include <cstdint>
#include <map>
#include <utility>

#include "session/QualityLadder.hpp"

namespace slabcast::session {

class PairBytesModel {
  public:
    // A JPEG pair of `pixels` (both eyes) at `quality` was `bytes`.
    void observe(int quality, int64_t pixels, std::size_t bytes);
    // The predicted bytes of such a pair; before anything was measured, PRIOR_BYTES_PER_PIXEL.
    double predict(int quality, int64_t pixels) const;
    // A quality-85 JPEG's bytes a pixel before a session has measured one: a little over the
    // phantom's 0.087 and ch2's 0.068 (LinkTest, full-size pairs at 20 Mbit/s). Without it a
    // session's first interactive pair was q85 at full size whatever the link: 45 KB, 180 ms of a
    // 2 Mbit/s link, which every command behind it waited for.
    static constexpr double PRIOR_BYTES_PER_PIXEL = 0.09;

  private:
    using Key = std::pair<int, int64_t>;  // quality, pixels
    std::map<Key, double> mBytes;         // smoothed bytes of a pair
};

struct LinkFit {
    int step = 0;
    int jpegQuality = 0;
    bool limited = false;  // the link made the choice cheaper than the adaptive pick's
};

// The JPEG qualities the link may lower an interactive pair to, best first. Below
// LINK_USUAL_MIN_QUALITY only as the last thing before a smaller image: the full-size image at 24
// pairs/s (LINK_FULL_SIZE_FRAME_MS). ch2's full-size pairs at quality 40 are 16 to 22 KB as a
// rotation drag turns, and 5 Mbit/s holds 20 to 21 KB at 24 pairs/s, so with 40 the lowest some
// drags fell to half size (9 to 15 of 90 pairs full size in 3 of 11 LinkTest runs).
inline constexpr int LINK_JPEG_QUALITIES[] = {90, 85, 80, 75, 70, 60, 50, 40, 35, 30};
inline constexpr int LINK_USUAL_MIN_QUALITY = 40;
// The share of the measured rate interactive pairs are sized for (headroom for headers and replies,
// and for the rate estimate's error).
inline constexpr double LINK_SHARE = 0.8;
// Before a smaller image, the pick's full-size step at any quality that fits at this pair interval
// (24 pairs/s): a reader dragging on a 5 Mbit/s link keeps every pixel at 24 to 28 pairs/s (ch2,
// LinkTest: quality 30 to 50 at 0.9 to 1.4 counts) rather than half of them at 30.
inline constexpr double LINK_FULL_SIZE_FRAME_MS = 1000.0 / 24;

// `fullPixels`: both eyes' pixels at scale 1; frameMs: the pair interval the link must keep up with.
LinkFit fitToLink(const QualityLadder& ladder, int step, int jpegQuality, const PairBytesModel& bytes,
                  double bytesPerSecond, double frameMs, int64_t fullPixels);

}  // namespace slabcast::session
