#pragma once
// The chest phantom's random numbers: a splitmix64 stream (anatomy jitter, and the Box-Muller normals
// of the noise table) and a counter-based hash (which table entry each voxel gets). They are written
// out here rather than taken from <random> because the standard distributions (std::normal_distribution,
// std::uniform_real_distribution) are not specified bit for bit and give different numbers under
// libstdc++, libc++ and MSVC; the phantom must give the same voxels everywhere. A value type and pure
// functions: any thread may use them, one PhantomRandom object per thread.

#include <cmath>
#include <cstdint>

namespace slabcast::volume {

// splitmix64 (Steele, Lea, Flood 2014; Vigna's reference): a 64-bit state advanced by the golden
// ratio and scrambled by a bijective mixer, good enough for anatomy jitter and noise.
class PhantomRandom {
  public:
    static constexpr uint64_t GOLDEN = 0x9E3779B97F4A7C15ull;

    explicit PhantomRandom(uint64_t seed) : mState(seed) {}

    static constexpr uint64_t mix(uint64_t z) {
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }

    uint64_t next() { return mix(mState += GOLDEN); }
    // Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

    // One standard normal pair by Box-Muller from two uniforms of this stream.
    void gaussianPair(double& first, double& second) {
        const uint64_t h = next();
        // u1 in (0, 1], never 0, so the log is finite; the tail is cut at about 6.7 sigma.
        const double u1 = (static_cast<double>(h >> 32) + 1.0) * 0x1.0p-32;
        const double u2 = static_cast<double>(h & 0xFFFFFFFFull) * 0x1.0p-32;
        const double r = std::sqrt(-2.0 * std::log(u1));
        const double angle = 6.283185307179586 * u2;
        first = r * std::cos(angle);
        second = r * std::sin(angle);
    }

    // The hash of (key, index): counter-based, so a voxel's noise depends on its index alone and not on
    // which thread paints it or in what order.
    static constexpr uint64_t hash(uint64_t key, uint64_t index) { return mix(key + (index + 1) * GOLDEN); }

  private:
    uint64_t mState;
};

}  // namespace slabcast::volume
