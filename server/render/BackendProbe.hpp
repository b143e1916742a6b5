#pragma once
// What --backend auto runs at start-up: each candidate backend is made, checked against the float64
// ReferenceRenderer on a small generated volume (a few views: mip, minip and mean, rotation, falloff,
// 8 and 16 bits; the conformance suite's tolerance: at least 99.9 % of each eye's pixels within one
// count), then timed on a short probe (a 256 x 256 stereo MIP of 15 planes through a generated chest,
// straight and rotated, every cache off, the median of a few pairs each). The fastest candidate that
// passed is kept, already made, and returned; the others are destroyed as soon as they lose.
//
// Threads: everything runs on the calling thread, which then owns the chosen renderer (for GL, the
// context is current there: call it on the thread that will render). The clock is injectable so the
// choice can be tested without timing (tests/render/BackendProbeTest.cpp).
//
// The winner keeps the probe's two volumes resident (about 2 MB); volume ids it hands out later
// simply follow theirs.

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "render/Renderer.hpp"

namespace slabcast::render {

using MakeRendererFn = std::function<proto::Result<std::unique_ptr<Renderer>>()>;

struct ProbeCandidate {
    std::string backend;  // a name from Backends.hpp, e.g. "gl"
    MakeRendererFn make;
};

struct ProbeOutcome {
    std::string backend;
    std::string renderer;  // its name(), once made
    bool started = false;
    bool correct = false;   // passed the check against the reference
    double straightMs = 0;  // median ms a probe pair, straight view (when correct)
    double rotatedMs = 0;   // the same, rotated (20, 30) degrees
    std::string problem;    // why it could not start, or failed the check or the probe
    double score() const { return 0.5 * (straightMs + rotatedMs); }  // ms a pair, what is compared
};

struct ProbeConfig {
    int warmupPairs = 1;        // per timed view, not timed
    int timedPairs = 5;         // per timed view, at most
    double maxMsPerView = 250;  // a view's timing stops early (after one pair at least) once spent
    // Monotonic time; steady_clock when empty.
    std::function<std::chrono::nanoseconds()> clock;
};

struct ProbeChoice {
    std::string backend;
    std::unique_ptr<Renderer> renderer;
    std::vector<ProbeOutcome> outcomes;  // one per candidate, in the candidates' order
    // One line for the log, e.g. "auto: cpu (cpu (AVX3, 2 threads)) 1.2 ms a pair; gl (gl-egl (...))
    // 14.1 ms a pair" with each candidate's timing or why it was rejected.
    std::string summary;
};

// Makes, checks and times the candidates in order and keeps the fastest correct one (the first on a
// tie). Fails (BackendError, the message saying each candidate's problem) when none passes.
proto::Result<ProbeChoice> probeBackends(const std::vector<ProbeCandidate>& candidates,
                                         const ProbeConfig& config = {});

// The probe's inputs, public for tests.
struct ProbeView {
    std::string what;  // e.g. "mip rotated 16 bits"
    proto::View view;
};
std::shared_ptr<const volume::Volume> probeCheckVolume();   // 24 x 20 x 12, structure and noise
std::vector<ProbeView> probeCheckViews();                   // 64 x 48 images
std::shared_ptr<const volume::Volume> probeTimingVolume();  // the chest phantom, 256 x 256 x 16
std::vector<ProbeView> probeTimingViews();                  // straight, then rotated

// The check of one pair against the reference's: empty when every eye has at most 0.1 % of its
// pixels more than one count off (at 16 bits, 257), else what is wrong.
std::string compareWithReference(const StereoPair& pair, const StereoPair& reference);

}  // namespace slabcast::render
