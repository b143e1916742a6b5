#include "render/ImageError.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

namespace slabcast::quality {

namespace {

using OIIO::ImageBuf;
using OIIO::ImageSpec;
namespace IBA = OIIO::ImageBufAlgo;

// Written through localpixels() on this thread: set_pixels converts in OpenImageIO's own thread
// pool, which the server's encoder thread must not fan out into (and TSan cannot see into).
ImageBuf countsBuffer(const payload::GreyImage& image) {
    ImageBuf buf(ImageSpec(image.width, image.height, 1, OIIO::TypeDesc::FLOAT), OIIO::InitializePixels::No);
    const float toCounts = image.bits == 16 ? 1.0f / 257.0f : 1.0f;
    auto* out = static_cast<float*>(buf.localpixels());
    std::transform(image.pixels.begin(), image.pixels.end(), out,
                   [&](uint16_t v) { return static_cast<float>(v) * toCounts; });
    return buf;
}

// Wang et al.'s window: 11x11, Gaussian of sigma 1.5, sum 1, centred on (0, 0) as convolve wants.
// (make_kernel's "gaussian" is cut at two sigma, so it is built here.)
ImageBuf ssimWindow() {
    ImageSpec spec(11, 11, 1, OIIO::TypeDesc::FLOAT);
    spec.x = spec.y = -5;
    spec.full_x = spec.full_y = -5;
    ImageBuf kernel(spec);
    std::vector<float> w(121);
    double sum = 0;
    for (int y = -5; y <= 5; ++y) {
        for (int x = -5; x <= 5; ++x) {
            sum += w[(y + 5) * 11 + x + 5] = static_cast<float>(std::exp(-(x * x + y * y) / (2 * 1.5 * 1.5)));
        }
    }
    for (float& v : w) {
        v = static_cast<float>(v / sum);
    }
    kernel.set_pixels(kernel.roi(), OIIO::TypeDesc::FLOAT, w.data());
    return kernel;
}

// Wang et al.'s SSIM, the mean of its map over the image.
proto::Result<double> ssim(const ImageBuf& a, const ImageBuf& b) {
    const ImageBuf kernel = ssimWindow();
    auto blur = [&](const ImageBuf& src) { return IBA::convolve(src, kernel, true); };
    const ImageBuf muA = blur(a), muB = blur(b);
    const ImageBuf aa = blur(IBA::mul(a, a)), bb = blur(IBA::mul(b, b)), ab = blur(IBA::mul(a, b));
    if (muA.has_error() || aa.has_error()) {
        return proto::makeError(proto::ErrorCode::Internal, "ssim: " + muA.geterror() + aa.geterror());
    }
    const double c1 = std::pow(0.01 * 255, 2), c2 = std::pow(0.03 * 255, 2);
    const ImageSpec& spec = a.spec();
    std::vector<float> ma(spec.image_pixels()), mb(ma.size()), saa(ma.size()), sbb(ma.size()), sab(ma.size());
    muA.get_pixels(a.roi(), OIIO::TypeDesc::FLOAT, ma.data());
    muB.get_pixels(a.roi(), OIIO::TypeDesc::FLOAT, mb.data());
    aa.get_pixels(a.roi(), OIIO::TypeDesc::FLOAT, saa.data());
    bb.get_pixels(a.roi(), OIIO::TypeDesc::FLOAT, sbb.data());
    ab.get_pixels(a.roi(), OIIO::TypeDesc::FLOAT, sab.data());
    double sum = 0;
    for (std::size_t i = 0; i < ma.size(); ++i) {
        const double mx = ma[i], my = mb[i];
        const double vx = saa[i] - mx * mx, vy = sbb[i] - my * my, cxy = sab[i] - mx * my;
        sum += ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
    }
    return ma.empty() ? 1.0 : sum / static_cast<double>(ma.size());
}

}  // namespace

proto::Result<ImageError> compareToReference(const payload::GreyImage& image,
                                             const payload::GreyImage& reference, bool withSsim,
                                             int threads) {
    if (image.width <= 0 || image.height <= 0 || reference.width <= 0 || reference.height <= 0) {
        return proto::makeError(proto::ErrorCode::BadField, "compareToReference: an empty image");
    }
    ImageBuf ref = countsBuffer(reference);
    ImageBuf test = countsBuffer(image);
    if (image.width != reference.width || image.height != reference.height) {
        // Bilinear, the two images' full windows mapped onto each other: the clients' upscale.
        ImageBuf up(ImageSpec(reference.width, reference.height, 1, OIIO::TypeDesc::FLOAT),
                    OIIO::InitializePixels::No);
        if (!IBA::resample(up, test, true, OIIO::ROI(), threads)) {
            return proto::makeError(proto::ErrorCode::Internal, "resample: " + up.geterror());
        }
        test = std::move(up);
    }
    // The fail threshold: "more than one count off", with room for float rounding of exact counts.
    const IBA::CompareResults c = IBA::compare(test, ref, 1.0f + 1e-3f, 0.5f, OIIO::ROI(), threads);
    // (c.error is set whenever a pixel fails the threshold, which is a result here, not a failure.)
    ImageError e;
    e.pixels = static_cast<std::size_t>(reference.width) * reference.height;
    e.maxCounts = c.maxerror;
    e.meanAbsCounts = c.meanerror;
    e.rmseCounts = c.rms_error;
    e.psnrDb =
        c.rms_error > 0 ? 20 * std::log10(255.0 / c.rms_error) : std::numeric_limits<double>::infinity();
    e.shareOver1 = static_cast<double>(c.nfail) / static_cast<double>(e.pixels);
    if (!withSsim) {
        return e;
    }
    auto s = ssim(test, ref);
    if (!s) {
        return s.error();
    }
    e.ssim = *s;
    return e;
}

ImageError combine(const std::vector<ImageError>& parts) {
    ImageError out;
    double sumAbs = 0, sumSq = 0, over = 0;
    out.ssim = parts.empty() ? 1 : 2;
    for (const ImageError& p : parts) {
        const double n = static_cast<double>(p.pixels);
        out.pixels += p.pixels;
        out.maxCounts = std::max(out.maxCounts, p.maxCounts);
        sumAbs += p.meanAbsCounts * n;
        sumSq += p.rmseCounts * p.rmseCounts * n;
        over += p.shareOver1 * n;
        out.ssim = std::min(out.ssim, p.ssim);
    }
    if (out.pixels > 0) {
        const double n = static_cast<double>(out.pixels);
        out.meanAbsCounts = sumAbs / n;
        out.rmseCounts = std::sqrt(sumSq / n);
        out.shareOver1 = over / n;
    }
    out.psnrDb = out.rmseCounts > 0 ? 20 * std::log10(255.0 / out.rmseCounts)
                                    : std::numeric_limits<double>::infinity();
    return out;
}

double reportedPsnr(double psnrDb) {
    return std::isfinite(psnrDb) ? std::min(psnrDb, 99.0) : 99.0;
}

}  // namespace slabcast::quality
