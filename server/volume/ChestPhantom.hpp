#pragma once
// The built-in default volume: a deterministic synthetic chest CT shaped like the reference paper's
// lung screening case (512 x 512 x 100 voxels of 0.7 x 0.7 x 2.5 mm by default). Same options, same
// voxels, on every machine.

#include <cstdint>

#include <glm/glm.hpp>

#include "volume/Volume.hpp"

namespace slabcast::volume {

// How the noise is correlated. White is independent per voxel, the hardest case for every reduced
// setting (a MIP picks the noise's maxima, which neither half size nor skipped planes keep). A CT
// scanner's noise is not white: filtered back-projection with a standard reconstruction kernel
// correlates it within a slice over about two pixels (its noise power spectrum peaks at mid
// frequencies and falls to near 0 at Nyquist), while slices 2.5 mm apart stay nearly independent.
// Kernel models that: white noise smoothed in-plane by a 5-tap binomial filter, then scaled back to
// the same standard deviation.
enum class PhantomNoise { White, Kernel };

struct PhantomOptions {
    glm::ivec3 dims{512, 512, 100};
    glm::dvec3 spacingMm{0.7, 0.7, 2.5};
    uint32_t seed = 1;
    double noiseHu = 20;  // standard deviation of the scanner-like noise
    PhantomNoise noise = PhantomNoise::White;
};

// The anatomy (PhantomAnatomy.hpp) is defined in mm about the volume's centre, so any dims and spacing
// sample the same patient; the seed changes only the noise (Gaussian, std noiseHu, clipped to
// [-1024, 3071]). dims <= 0 give an empty volume; a spacing that is not a positive number becomes 1 mm;
// noiseHu <= 0 (or NaN) gives a noise-free volume. Takes about 0.7 CPU-seconds for the default grid,
// split over two threads from 2^20 voxels; any thread may call it.
Volume makeChestPhantom(const PhantomOptions& options = {});

}  // namespace slabcast::volume
