#include "slabcast/payload/Vp9Encoder.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <tuple>

#include "SideBySideLuma.hpp"

extern "C" {
#include <vpx/vp8cx.h>
#include <vpx/vpx_encoder.h>
}

namespace slabcast::payload {

using proto::ErrorCode;
using proto::makeError;

struct Vp9Encoder::Vpx {
    vpx_codec_ctx_t codec{};
    bool codecOpen = false;
    vpx_image_t image{};
    bool imageAllocated = false;

    ~Vpx() {
        if (imageAllocated) {
            vpx_img_free(&image);
        }
        if (codecOpen) {
            vpx_codec_destroy(&codec);
        }
    }
};

namespace {

std::string vpxError(const char* call, vpx_codec_ctx_t& codec) {
    const char* detail = vpx_codec_error_detail(&codec);
    return std::string(call) + ": " + vpx_codec_error(&codec) +
           (detail ? std::string(" (") + detail + ")" : "");
}

}  // namespace

Vp9Encoder::Vp9Encoder(Vp9Options options) : mOptions(options) {}

Vp9Encoder::~Vp9Encoder() = default;

proto::Result<void> Vp9Encoder::open(int width, int height) {
    mVpx.reset();
    auto v = std::make_unique<Vpx>();
    vpx_codec_iface_t* iface = vpx_codec_vp9_cx();
    vpx_codec_enc_cfg_t cfg{};
    if (vpx_codec_enc_config_default(iface, &cfg, 0) != VPX_CODEC_OK) {
        return makeError(ErrorCode::Internal, "vpx_codec_enc_config_default failed");
    }
    cfg.g_w = static_cast<unsigned>(width);
    cfg.g_h = static_cast<unsigned>(height);
    cfg.g_timebase = {1, mOptions.fps};
    cfg.g_threads = 1;
    cfg.g_pass = VPX_RC_ONE_PASS;
    cfg.g_lag_in_frames = 0;
    cfg.g_error_resilient = 0;
    cfg.rc_end_usage = VPX_CBR;
    cfg.rc_target_bitrate = static_cast<unsigned>(std::max(1, mOptions.bitrateKbps));
    // Never drop a frame: the h264 stream does not either, and a client must see every pair.
    cfg.rc_dropframe_thresh = 0;
    // The buffer in ms, as x264's VBV holds bufferFrames frames: how far one frame may go over.
    const auto bufferMs = static_cast<unsigned>(std::lround(1000 * mOptions.bufferFrames / mOptions.fps));
    cfg.rc_buf_sz = std::max(1U, bufferMs);
    cfg.rc_buf_initial_sz = std::max(1U, bufferMs * 5 / 6);
    cfg.rc_buf_optimal_sz = std::max(1U, bufferMs * 5 / 6);
    cfg.rc_undershoot_pct = 50;
    cfg.rc_overshoot_pct = 50;
    cfg.rc_min_quantizer = 2;
    cfg.rc_max_quantizer = 63;
    // A keyframe only when made (the first frame, a new size, a request), as the h264 stream does.
    cfg.kf_mode = VPX_KF_DISABLED;
    if (const vpx_codec_err_t e = vpx_codec_enc_init(&v->codec, iface, &cfg, 0); e != VPX_CODEC_OK) {
        return makeError(ErrorCode::Internal,
                         std::string("vpx_codec_enc_init: ") + vpx_codec_err_to_string(e));
    }
    v->codecOpen = true;
    const auto control = [&](int id, int value, const char* name) -> proto::Result<void> {
        if (vpx_codec_control_(&v->codec, id, value) != VPX_CODEC_OK) {
            return makeError(ErrorCode::Internal, vpxError(name, v->codec));
        }
        return {};
    };
    // The tune stays libvpx's default (VP9E_SET_TUNE_CONTENT: default, not screen).
    for (const auto& [id, value, name] :
         {std::tuple{static_cast<int>(VP8E_SET_CPUUSED), mOptions.cpuUsed, "VP8E_SET_CPUUSED"},
          std::tuple{static_cast<int>(VP9E_SET_AQ_MODE), mOptions.aqMode, "VP9E_SET_AQ_MODE"},
          std::tuple{static_cast<int>(VP9E_SET_COLOR_RANGE), 1, "VP9E_SET_COLOR_RANGE"},
          std::tuple{static_cast<int>(VP9E_SET_ROW_MT), 0, "VP9E_SET_ROW_MT"}}) {
        if (auto r = control(id, value, name); !r) {
            return r.error();
        }
    }
    if (!vpx_img_alloc(&v->image, VPX_IMG_FMT_I420, static_cast<unsigned>(width),
                       static_cast<unsigned>(height), 32)) {
        return makeError(ErrorCode::Internal, "vpx_img_alloc failed");
    }
    v->imageAllocated = true;
    v->image.range = VPX_CR_FULL_RANGE;
    // Flat chroma, written once: only the luma changes from frame to frame.
    for (int plane = 1; plane < 3; ++plane) {
        std::memset(v->image.planes[plane], 128,
                    static_cast<std::size_t>(v->image.stride[plane]) * (height / 2));
    }
    mVpx = std::move(v);
    mWidth = width;
    mHeight = height;
    return {};
}

proto::Result<VideoFrame> Vp9Encoder::encode(const StereoPair& pair, bool mono, bool keyframe) {
    const auto picture = detail::sideBySidePicture(pair, mono, "vp9");
    if (!picture) {
        return picture.error();
    }
    const int width = picture->width;
    const int height = picture->height;
    if (!mVpx || width != mWidth || height != mHeight) {
        if (auto opened = open(width, height); !opened) {
            return opened.error();
        }
        keyframe = true;
    }
    vpx_image_t& image = mVpx->image;
    detail::fillSideBySideLuma(pair, mono, image.planes[0], image.stride[0], width, height);
    const vpx_enc_frame_flags_t flags = keyframe ? VPX_EFLAG_FORCE_KF : 0;
    if (vpx_codec_encode(&mVpx->codec, &image, static_cast<vpx_codec_pts_t>(mFrames), 1, flags,
                         VPX_DL_REALTIME) != VPX_CODEC_OK) {
        return makeError(ErrorCode::Internal, vpxError("vpx_codec_encode", mVpx->codec));
    }
    VideoFrame frame;
    int packets = 0;
    vpx_codec_iter_t iter = nullptr;
    while (const vpx_codec_cx_pkt_t* pkt = vpx_codec_get_cx_data(&mVpx->codec, &iter)) {
        if (pkt->kind != VPX_CODEC_CX_FRAME_PKT) {
            continue;
        }
        const auto* data = static_cast<const uint8_t*>(pkt->data.frame.buf);
        frame.bytes.insert(frame.bytes.end(), data, data + pkt->data.frame.sz);
        frame.keyframe = frame.keyframe || (pkt->data.frame.flags & VPX_FRAME_IS_KEY) != 0;
        ++packets;
    }
    if (packets == 0) {
        // No lag and no frame dropping: a frame in is a frame out.
        return makeError(ErrorCode::Internal, "vpx_codec_encode held a frame back or dropped it");
    }
    ++mFrames;
    return frame;
}

}  // namespace slabcast::payload
