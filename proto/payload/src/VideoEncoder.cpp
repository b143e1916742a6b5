#include "slabcast/payload/VideoEncoder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

#include "SideBySideLuma.hpp"

extern "C" {
#include <x264.h>
}

namespace slabcast::payload {

using proto::ErrorCode;
using proto::makeError;

struct VideoEncoder::X264 {
    x264_param_t param{};
    x264_t* encoder = nullptr;
    x264_picture_t picture{};
    bool pictureAllocated = false;

    ~X264() {
        if (pictureAllocated) {
            x264_picture_clean(&picture);
        }
        if (encoder) {
            x264_encoder_close(encoder);
        }
    }
};

namespace {

// The VBV rates: the buffer bounds how far one frame may go over the frame's share, so that a frame
// never takes longer than about vbvFrames frame times on a link of the target rate.
void setRates(x264_param_t& p, int kbps, const VideoOptions& o) {
    p.rc.i_rc_method = X264_RC_ABR;
    p.rc.i_bitrate = kbps;
    p.rc.i_vbv_max_bitrate = kbps;
    p.rc.i_vbv_buffer_size = std::max(1, static_cast<int>(kbps * o.vbvFrames / o.fps));
}

StereoPair shownPair(const x264_image_t& img, int eyeWidth, int eyeHeight, bool mono) {
    StereoPair out;
    for (int eye = 0; eye < 2; ++eye) {
        GreyImage& image = eye == 0 ? out.left : out.right;
        image = GreyImage{eyeWidth, eyeHeight, 8,
                          std::vector<uint16_t>(static_cast<std::size_t>(eyeWidth) * eyeHeight)};
        const int x0 = mono ? 0 : eye * eyeWidth;
        for (int y = 0; y < eyeHeight; ++y) {
            const uint8_t* row = img.plane[0] + static_cast<std::ptrdiff_t>(y) * img.i_stride[0] + x0;
            std::copy(row, row + eyeWidth, image.pixels.begin() + static_cast<std::ptrdiff_t>(y) * eyeWidth);
        }
    }
    return out;
}

// The luma planes' mean absolute difference over width x height (the picture without its padding).
double loss(const x264_image_t& given, const x264_image_t& decoded, int width, int height) {
    uint64_t sum = 0;
    for (int y = 0; y < height; ++y) {
        const uint8_t* a = given.plane[0] + static_cast<std::ptrdiff_t>(y) * given.i_stride[0];
        const uint8_t* b = decoded.plane[0] + static_cast<std::ptrdiff_t>(y) * decoded.i_stride[0];
        for (int x = 0; x < width; ++x) {
            sum += static_cast<uint64_t>(std::abs(static_cast<int>(a[x]) - static_cast<int>(b[x])));
        }
    }
    return static_cast<double>(sum) / (static_cast<double>(width) * height);
}

}  // namespace

VideoEncoder::VideoEncoder(VideoOptions options) : mOptions(std::move(options)) {}

VideoEncoder::~VideoEncoder() = default;

proto::Result<void> VideoEncoder::open(int width, int height) {
    mX264.reset();
    auto x = std::make_unique<X264>();
    x264_param_t& p = x->param;
    if (x264_param_default_preset(&p, mOptions.preset.c_str(), "zerolatency") < 0) {
        return makeError(ErrorCode::BadField, "x264_param_default_preset: no preset " + mOptions.preset);
    }
    p.i_log_level = X264_LOG_NONE;
    p.i_threads = std::max(1, mOptions.threads);
    p.b_sliced_threads = p.i_threads > 1;  // frame threads would add a frame of delay each
    p.i_width = width;
    p.i_height = height;
    p.i_csp = X264_CSP_I420;
    p.i_fps_num = static_cast<uint32_t>(mOptions.fps);
    p.i_fps_den = 1;
    p.i_bframe = 0;
    p.rc.i_lookahead = 0;
    p.rc.b_mb_tree = 0;
    // IDRs only when made (open, new size, a request): a periodic one would cost a big frame for
    // nothing, since every frame is delivered.
    p.i_keyint_max = X264_KEYINT_MAX_INFINITE;
    p.b_repeat_headers = 1;  // SPS and PPS before every IDR: each keyframe starts a stream
    p.b_annexb = 1;
    p.vui.b_fullrange = 1;  // display values 0..255, not video's 16..235
    p.b_full_recon = mOptions.reconstruct || mOptions.measureLoss ? 1 : 0;
    mAppliedKbps = paceKbps();
    setRates(p, mAppliedKbps, mOptions);
    if (x264_param_apply_profile(&p, "high") < 0) {
        return makeError(ErrorCode::Internal, "x264_param_apply_profile(high) failed");
    }
    x->encoder = x264_encoder_open(&p);
    if (!x->encoder) {
        return makeError(ErrorCode::Internal, "x264_encoder_open failed for " + std::to_string(width) + "x" +
                                                  std::to_string(height));
    }
    if (x264_picture_alloc(&x->picture, X264_CSP_I420, width, height) < 0) {
        return makeError(ErrorCode::Internal, "x264_picture_alloc failed");
    }
    x->pictureAllocated = true;
    // Flat chroma, written once: only the luma changes from frame to frame.
    for (int plane = 1; plane < 3; ++plane) {
        std::memset(x->picture.img.plane[plane], 128,
                    static_cast<std::size_t>(x->picture.img.i_stride[plane]) * (height / 2));
    }
    mX264 = std::move(x);
    mWidth = width;
    mHeight = height;
    return {};
}

int VideoEncoder::paceKbps() const {
    const double intervalMs = mPaceMs > 0 ? mPaceMs : mIntervalMs;
    const double scale = mOptions.realTime && intervalMs > 0
                             ? std::clamp(intervalMs * mOptions.fps / 1000, 1.0, MAX_PACE_SCALE)
                             : 1.0;
    return static_cast<int>(std::lround(mOptions.bitrateKbps * scale));
}

void VideoEncoder::observePace() {
    const auto now = std::chrono::steady_clock::now();
    if (mOptions.realTime && mFrames > 0) {
        // A pause (the reader stopped dragging) is not the pace: intervals count up to 250 ms.
        const double dt =
            std::clamp(std::chrono::duration<double, std::milli>(now - mLastFrameAt).count(), 0.0, 250.0);
        mIntervalMs = mIntervalMs > 0 ? 0.8 * mIntervalMs + 0.2 * dt : dt;
    }
    mLastFrameAt = now;
}

void VideoEncoder::setBitrateKbps(int kbps) {
    mOptions.bitrateKbps = std::max(1, kbps);
}

void VideoEncoder::setPaceMs(double ms) {
    mPaceMs = std::max(0.0, ms);
}

proto::Result<VideoFrame> VideoEncoder::encode(const StereoPair& pair, bool mono, bool keyframe) {
    const auto picture = detail::sideBySidePicture(pair, mono, "h264");
    if (!picture) {
        return picture.error();
    }
    const int width = picture->width;
    const int height = picture->height;
    if (!mX264 || width != mWidth || height != mHeight) {
        if (auto opened = open(width, height); !opened) {
            return opened.error();
        }
        keyframe = true;
    }
    observePace();
    // A new rate (asked for, or the pace moved it by more than 5 %) at the next frame, without an IDR.
    if (const int kbps = paceKbps(); std::abs(kbps - mAppliedKbps) * 20 > mAppliedKbps) {
        x264_param_t p = mX264->param;
        setRates(p, kbps, mOptions);
        if (x264_encoder_reconfig(mX264->encoder, &p) == 0) {
            mX264->param = p;
            mAppliedKbps = kbps;
        }
    }
    x264_picture_t& in = mX264->picture;
    detail::fillSideBySideLuma(pair, mono, in.img.plane[0], in.img.i_stride[0], width, height);
    in.i_type = keyframe ? X264_TYPE_IDR : X264_TYPE_AUTO;
    in.i_pts = static_cast<int64_t>(mFrames);
    x264_picture_t out;
    x264_picture_init(&out);
    x264_nal_t* nals = nullptr;
    int count = 0;
    const int bytes = x264_encoder_encode(mX264->encoder, &nals, &count, &in, &out);
    if (bytes < 0) {
        return makeError(ErrorCode::Internal, "x264_encoder_encode failed");
    }
    if (bytes == 0 || count <= 0) {
        // zerolatency has no delay: a frame in is a frame out.
        return makeError(ErrorCode::Internal, "x264_encoder_encode held a frame back");
    }
    ++mFrames;
    VideoFrame frame;
    // The NALs of one call are contiguous in x264's buffer.
    frame.bytes.assign(nals[0].p_payload, nals[0].p_payload + bytes);
    frame.keyframe = out.b_keyframe != 0;
    if (mOptions.reconstruct) {
        frame.shown = shownPair(out.img, pair.left.width, pair.left.height, mono);
    }
    if (mOptions.measureLoss) {
        frame.lossCounts = loss(in.img, out.img, (mono ? 1 : 2) * pair.left.width, pair.left.height);
    }
    return frame;
}

}  // namespace slabcast::payload
