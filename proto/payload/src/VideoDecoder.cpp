#include "slabcast/payload/VideoDecoder.hpp"

#include <algorithm>
#include <string>
#include <vector>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/error.h>
#include <libavutil/frame.h>
}

namespace slabcast::payload {

using proto::ErrorCode;
using proto::makeError;

struct VideoDecoder::AvCodec {
    AVCodecContext* context = nullptr;
    AVPacket* packet = nullptr;
    AVFrame* frame = nullptr;
    std::vector<uint8_t> padded;  // libavcodec reads up to AV_INPUT_BUFFER_PADDING_SIZE past the end

    ~AvCodec() {
        av_frame_free(&frame);
        av_packet_free(&packet);
        avcodec_free_context(&context);
    }
};

namespace {

std::string avError(const char* call, int code) {
    char text[AV_ERROR_MAX_STRING_SIZE] = {};
    av_strerror(code, text, sizeof text);
    return std::string(call) + ": " + text;
}

}  // namespace

const char* videoCodecName(VideoCodec codec) {
    return codec == VideoCodec::Vp9 ? "vp9" : "h264";
}

VideoDecoder::VideoDecoder(VideoCodec codec) : mCodec(codec) {}

VideoDecoder::~VideoDecoder() = default;

proto::Result<StereoPair> VideoDecoder::decode(std::span<const uint8_t> accessUnit, bool keyframe, int width,
                                               int height, bool mono) {
    const std::string name = videoCodecName(mCodec);
    if (!keyframe && !mSynced) {
        return makeError(ErrorCode::CorruptData,
                         name + ": a P-frame with no keyframe before it (waiting for one)");
    }
    if (width <= 0 || height <= 0) {
        return makeError(ErrorCode::CorruptData, name + ": bad image shape");
    }
    if (!mAv) {
        auto av = std::make_unique<AvCodec>();
        // By name for vp9: libavcodec's native decoder, not the libvpx wrapper it may also carry.
        const AVCodec* codec = mCodec == VideoCodec::Vp9 ? avcodec_find_decoder_by_name("vp9")
                                                         : avcodec_find_decoder(AV_CODEC_ID_H264);
        if (!codec) {
            return makeError(ErrorCode::Unsupported, "avcodec_find_decoder: no " + name + " decoder");
        }
        av->context = avcodec_alloc_context3(codec);
        av->packet = av_packet_alloc();
        av->frame = av_frame_alloc();
        if (!av->context || !av->packet || !av->frame) {
            return makeError(ErrorCode::Internal, "libavcodec: out of memory");
        }
        // One thread: frame threads would hold pictures back.
        av->context->thread_count = 1;
        av->context->flags |= AV_CODEC_FLAG_LOW_DELAY;
        if (const int e = avcodec_open2(av->context, codec, nullptr); e < 0) {
            return makeError(ErrorCode::Internal, avError("avcodec_open2", e));
        }
        mAv = std::move(av);
    }
    mSynced = false;  // until this frame decodes cleanly
    AvCodec& av = *mAv;
    av.padded.assign(accessUnit.begin(), accessUnit.end());
    av.padded.resize(accessUnit.size() + AV_INPUT_BUFFER_PADDING_SIZE, 0);
    av.packet->data = av.padded.data();
    av.packet->size = static_cast<int>(accessUnit.size());
    if (const int e = avcodec_send_packet(av.context, av.packet); e < 0) {
        return makeError(ErrorCode::CorruptData, avError("avcodec_send_packet", e));
    }
    if (const int e = avcodec_receive_frame(av.context, av.frame); e < 0) {
        return makeError(ErrorCode::CorruptData, avError("avcodec_receive_frame", e));
    }
    const AVFrame& f = *av.frame;
    const int frameWidth = (mono ? 1 : 2) * width;
    if (f.decode_error_flags != 0 || (f.flags & AV_FRAME_FLAG_CORRUPT) != 0) {
        return makeError(ErrorCode::CorruptData, name + ": the picture decoded with errors");
    }
    if (f.width < frameWidth || f.height < height || f.width > frameWidth + 1 || f.height > height + 1) {
        return makeError(ErrorCode::CorruptData, name + ": a picture of " + std::to_string(f.width) + "x" +
                                                     std::to_string(f.height) + ", the header says " +
                                                     std::to_string(frameWidth) + "x" +
                                                     std::to_string(height));
    }
    StereoPair out;
    for (int eye = 0; eye < 2; ++eye) {
        GreyImage& image = eye == 0 ? out.left : out.right;
        image = GreyImage{width, height, 8, std::vector<uint16_t>(static_cast<std::size_t>(width) * height)};
        const int x0 = mono ? 0 : eye * width;
        for (int y = 0; y < height; ++y) {
            const uint8_t* row = f.data[0] + static_cast<std::ptrdiff_t>(y) * f.linesize[0] + x0;
            std::copy(row, row + width, image.pixels.begin() + static_cast<std::ptrdiff_t>(y) * width);
        }
    }
    av_frame_unref(av.frame);
    mSynced = true;
    ++mFrames;
    return out;
}

}  // namespace slabcast::payload
