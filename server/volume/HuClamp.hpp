#pragma once
// HuClamp: turns a loader's stored values (after rescale slope/intercept) into int16 HU, rounding to
// the nearest integer and clamping what int16 cannot hold. It counts what it clamped so the loader can
// warn once per file rather than once per voxel. One per load, used from the loading thread only.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>

namespace slabcast::volume {

class HuClamp {
  public:
    int16_t operator()(double value) {
        if (std::isnan(value)) {
            ++mClamped;
            return 0;
        }
        constexpr double LO = std::numeric_limits<int16_t>::min();
        constexpr double HI = std::numeric_limits<int16_t>::max();
        const double r = std::nearbyint(value);
        if (r < LO || r > HI) {
            ++mClamped;
            return static_cast<int16_t>(r < LO ? LO : HI);
        }
        return static_cast<int16_t>(r);
    }

    // Converts n stored values of type T with slope and intercept into out.
    template <class T>
    void convert(const T* in, std::size_t n, double slope, double intercept, int16_t* out) {
        for (std::size_t i = 0; i < n; ++i) {
            out[i] = (*this)(static_cast<double>(in[i]) * slope + intercept);
        }
    }

    std::size_t clampedCount() const { return mClamped; }

    // Calls warn (when set and something was clamped) with one line naming the file and the count.
    void warnIfClamped(const std::function<void(const std::string&)>& warn, const std::string& file) const {
        if (mClamped > 0 && warn) {
            warn(file + ": " + std::to_string(mClamped) +
                 " voxel values outside int16 (or NaN) were clamped to [-32768, 32767] (NaN to 0)");
        }
    }

  private:
    std::size_t mClamped = 0;
};

}  // namespace slabcast::volume
