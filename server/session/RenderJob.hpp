#pragma once
// What a render worker renders and hands its encoder: one session's job, and a group's render.
// Plain data, made by SessionSlots::pickJobs under the RenderService's mutex and then owned by the
// thread working on it (the render thread, then its encoder thread).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/Renderer.hpp"
#include "session/SessionRequest.hpp"
#include "session/SessionVideo.hpp"
#include "slabcast/payload/StereoPair.hpp"
#include "volume/Volume.hpp"

namespace slabcast::session {

enum class PairQuality { Interactive, Final };

struct RenderJob {
    uint64_t sessionId = 0;
    uint64_t version = 0;
    PairQuality quality = PairQuality::Final;
    SessionRequest request;
    std::shared_ptr<const volume::Volume> volume;  // held by the store when picked
    proto::View effectiveView;                     // the view as rendered (interactive scale applied)
    render::RenderOptions renderOptions;           // a fixed refined setting's (else the defaults)
    std::string renderKey;
    std::string encodeKey;
    proto::Encoding encoding = proto::Encoding::Raw;
    int jpegQuality = 0;
    int ladderStep = 0;          // the quality ladder step rendered; -1: a fixed setting not on the ladder
    double errorCounts = 0;      // the step's error reported in the header (ErrorCalibration or the ladder's)
    std::string calibrationKey;  // the volume and the full-quality view: which final measures which pair
    // A JPEG pair whose encoding's own loss the calibration still wants (at this sent scale): the
    // encoder decodes it and compares (VolumeCalibrations::observeCodecLoss).
    bool measureCodecLoss = false;
    int sentScale = 1;
    // h264: the session's stream (its encode key is the session's own: never shared nor cached), the
    // bitrate its link allows and the interval its frames are planned for (SessionSlots::chooseVideo).
    std::shared_ptr<SessionVideo> video;
    int videoKbps = 0;
    double videoPaceMs = 0;

    bool mono() const { return effectiveView.stereo.parallaxDeg == 0; }
    // The header's error_centicounts: 0 for the accurate step, the step's error, or
    // FRAME_ERROR_UNMEASURED for a fixed setting off the ladder.
    uint16_t reportedCentiCounts() const {
        if (quality == PairQuality::Final) {
            return 0;
        }
        // Step 0's error is 0 unless the interactive encoding is lossy (ErrorCalibration::errors).
        return ladderStep < 0 ? proto::FRAME_ERROR_UNMEASURED
                              : static_cast<uint16_t>(std::min(65534.0, std::round(100 * errorCounts)));
    }
};

// What the render thread hands the encoder thread: one group's render (or its failure) and the
// encodings the cache already had.
struct EncodeWork {
    std::vector<RenderJob> jobs;
    std::map<std::string, std::shared_ptr<const EncodedPair>> encoded;
    // Shared, read-only, with the worker's idle calibration, which keeps the newest final's (a copy
    // of every final pair cost the encoder thread 1 MB of memcpy and fresh pages).
    std::shared_ptr<const payload::StereoPair> images;
    render::RenderStats stats;
    uint32_t renderUs = 0;
    std::optional<proto::Error> failure;
};

}  // namespace slabcast::session
