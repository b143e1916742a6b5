#pragma once
// How far one eye's image is from the float64 reference's, in 8-bit display counts (a 16-bit image's
// values are divided by 257 first, so every setting is compared on one scale). A smaller image (an
// interactive pair at 1/scale) is upscaled bilinearly to the reference's size first, as the clients
// show it. Mean, RMS and max errors and the count of pixels more than one count off come from
// OpenImageIO's ImageBufAlgo::compare; PSNR is 20 log10(255 / RMSE); SSIM is Wang et al.'s (2004):
// 11x11 Gaussian windows of sigma 1.5, C1 = (0.01 * 255)^2, C2 = (0.03 * 255)^2, its local moments
// from ImageBufAlgo::convolve (OpenImageIO has no SSIM of its own).

#include <cstddef>
#include <vector>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::quality {

struct ImageError {
    double maxCounts = 0;
    double meanAbsCounts = 0;
    double rmseCounts = 0;
    double psnrDb = 0;  // +inf when identical (reported as 99 in tables and JSON)
    double ssim = 1;
    double shareOver1 = 0;  // of pixels more than 1 count off
    std::size_t pixels = 0;
};

// withSsim false skips SSIM (five 11x11 convolutions, most of the cost) and leaves it at 1: the
// server's calibration needs only the mean error. threads is OpenImageIO's nthreads: 0 its own
// pool (the bench), 1 the calling thread only (the server's encoder thread, which must not fan out
// into a pool of OpenImageIO's beside the renderers' own).
proto::Result<ImageError> compareToReference(const payload::GreyImage& image,
                                             const payload::GreyImage& reference, bool withSsim = true,
                                             int threads = 0);

// Many comparisons as one: max of maxima, pixel-weighted mean, RMSE and share over every pixel,
// PSNR from that RMSE, the least SSIM (the worst view decides).
ImageError combine(const std::vector<ImageError>& parts);

// PSNR for tables and JSON: an exact match's +inf as 99 dB.
double reportedPsnr(double psnrDb);

}  // namespace slabcast::quality
