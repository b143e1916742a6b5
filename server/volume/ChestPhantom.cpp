#include "volume/ChestPhantom.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <system_error>
#include <thread>
#include <vector>

#include "volume/PhantomAnatomy.hpp"
#include "volume/PhantomRandom.hpp"

namespace slabcast::volume {

namespace {

// Voxel centres along one axis, in volume space: (n + 0.5 - count / 2) * spacing.
std::vector<double> axisCentres(int count, double spacing) {
    std::vector<double> c(static_cast<std::size_t>(count));
    for (int n = 0; n < count; ++n) {
        c[static_cast<std::size_t>(n)] = (n + 0.5 - count * 0.5) * spacing;
    }
    return c;
}

// Paints one axial slice at a time: the background, then every shape whose z range meets the slice,
// each only over its bounding box in that slice. Shapes are painted with partial-volume edges: a
// voxel's coverage by a shape is estimated from its signed distance d to the surface and the voxel
// box's half-extent h along the surface normal (see coverage()), and the voxel moves
// that fraction of the way to the shape's value. This is what a scanner's slice profile does to thin
// structures: a 1 mm vessel lying between two 2.5 mm slices shows faintly in both instead of vanishing,
// so MIPs of thin slabs show continuous vessels, and any grid samples the same anatomy. Any thread may
// paint any slice.
class SlicePainter {
  public:
    SlicePainter(const PhantomAnatomy& anatomy, glm::ivec3 dims, glm::dvec3 spacing)
        : mAnatomy(anatomy),
          mDims(dims),
          mSpacing(spacing),
          mPad(0.5 * glm::length(spacing)),
          mPadXy(0.5 * glm::length(glm::dvec2(spacing))),
          mXs(axisCentres(dims.x, spacing.x)),
          mYs(axisCentres(dims.y, spacing.y)) {}

    void paint(int k, int16_t* slice) const {
        const double z = (k + 0.5 - mDims.z * 0.5) * mSpacing.z;
        for (int j = 0; j < mDims.y; ++j) {
            mAnatomy.backgroundRow(mYs[static_cast<std::size_t>(j)], z, mXs.data(), mDims.x,
                                   slice + static_cast<std::ptrdiff_t>(j) * mDims.x);
        }
        for (const PhantomShape& s : mAnatomy.shapes()) {
            if (z < s.zMinMm() - mPad || z > s.zMaxMm() + mPad) {
                continue;
            }
            std::visit([&](const auto& g) { paintShape(g, s.hu, z, slice); }, s.geometry);
        }
    }

  private:
    struct Range {
        int lo = 0, hi = -1;  // inclusive; empty when lo > hi
    };

    // The voxel indices whose centres lie in [loMm, hiMm] along an axis.
    static Range indexRange(double loMm, double hiMm, int count, double spacing) {
        const double half = count * 0.5 - 0.5;
        const double lo = std::clamp(std::ceil(loMm / spacing + half), 0.0, static_cast<double>(count));
        const double hi = std::clamp(std::floor(hiMm / spacing + half), -1.0, static_cast<double>(count - 1));
        return {static_cast<int>(lo), static_cast<int>(hi)};
    }

    // Half the voxel box's extent along the unit vector n (its support function).
    double halfExtent(glm::dvec3 n) const {
        return 0.5 * (std::abs(n.x) * mSpacing.x + std::abs(n.y) * mSpacing.y + std::abs(n.z) * mSpacing.z);
    }
    // The fraction of the voxel's extent [rho - h, rho + h] along the normal that lies inside a solid
    // spanning [-radius, radius] there (a tube's or sphere's diameter): unlike clamp(1/2 - d / 2h) it
    // does not inflate structures thinner than a voxel, so coarse grids keep the same mean.
    static double coverage(double rhoMm, double radiusMm, double h) {
        return std::clamp((std::min(rhoMm + h, radiusMm) - std::max(rhoMm - h, -radiusMm)) / (2 * h), 0.0,
                          1.0);
    }

    // Calls coverageAt(x, y) for each voxel of the box and blends the voxel towards hu by it.
    template <typename Coverage>
    void blendBox(glm::dvec2 lo, glm::dvec2 hi, int16_t hu, int16_t* slice, Coverage&& coverageAt) const {
        const Range ri = indexRange(lo.x, hi.x, mDims.x, mSpacing.x);
        const Range rj = indexRange(lo.y, hi.y, mDims.y, mSpacing.y);
        for (int j = rj.lo; j <= rj.hi; ++j) {
            const double y = mYs[static_cast<std::size_t>(j)];
            int16_t* row = slice + static_cast<std::ptrdiff_t>(j) * mDims.x;
            for (int i = ri.lo; i <= ri.hi; ++i) {
                const double c = coverageAt(mXs[static_cast<std::size_t>(i)], y);
                if (c >= 1) {
                    row[i] = hu;
                } else if (c > 0) {
                    row[i] = static_cast<int16_t>(std::floor(row[i] + c * (hu - row[i]) + 0.5));
                }
            }
        }
    }

    void paintShape(const PhantomCapsule& c, int16_t hu, double z, int16_t* slice) const {
        const glm::dvec3 d = c.bMm - c.aMm;
        const double reach = c.radiusMm + mPad;
        // Only the part of the segment within reach of the plane can touch it.
        double t0 = 0, t1 = 1;
        if (std::abs(d.z) > 1e-12) {
            double ta = (z - reach - c.aMm.z) / d.z, tb = (z + reach - c.aMm.z) / d.z;
            if (ta > tb) {
                std::swap(ta, tb);
            }
            t0 = std::max(0.0, ta);
            t1 = std::min(1.0, tb);
            if (t0 > t1) {
                return;
            }
        } else if (std::abs(z - c.aMm.z) > reach) {
            return;
        }
        const glm::dvec2 p0 = glm::dvec2(c.aMm + t0 * d), p1 = glm::dvec2(c.aMm + t1 * d);
        const double dd = glm::dot(d, d);
        const double inv = dd > 0 ? 1.0 / dd : 0.0;
        const double r = c.radiusMm;
        const double reach2 = reach * reach;
        const double inner = std::max(0.0, r - mPad);
        const double inner2 = inner * inner;
        const double wz = z - c.aMm.z;
        const bool thin = r < mPad;
        const glm::dvec3 axis = dd > 0 ? d / std::sqrt(dd) : glm::dvec3(0, 0, 1);
        const glm::dvec3 across = std::abs(axis.z) < 0.9
                                      ? glm::normalize(glm::cross(axis, glm::dvec3(0, 0, 1)))
                                      : glm::dvec3(1, 0, 0);
        blendBox(glm::min(p0, p1) - reach, glm::max(p0, p1) + reach, hu, slice, [&](double x, double y) {
            const glm::dvec3 w{x - c.aMm.x, y - c.aMm.y, wz};
            const double t = std::clamp(glm::dot(w, d) * inv, 0.0, 1.0);
            const glm::dvec3 e = w - t * d;
            const double e2 = glm::dot(e, e);
            if (e2 >= reach2) {
                return 0.0;
            }
            if (e2 <= inner2 && inner > 0) {
                return 1.0;
            }
            const double dist = std::sqrt(e2);
            const glm::dvec3 n = dist > 1e-9 ? e / dist : across;
            const double cover = coverage(dist, r, halfExtent(n));
            if (!thin) {
                return cover;
            }
            // A tube thinner than the voxel also fills only part of it across both the axis and n.
            const glm::dvec3 b = glm::cross(axis, n);
            const double bl = glm::length(b);
            return bl > 1e-9 ? cover * std::min(1.0, r / halfExtent(b / bl)) : cover;
        });
    }

    void paintShape(const PhantomEllipsoid& e, int16_t hu, double z, int16_t* slice) const {
        const glm::dvec3 a = e.semiAxesMm;
        const double dzPad = (z - e.centreMm.z) / (a.z + mPad);
        const double f = 1 - dzPad * dzPad;
        if (f < 0) {
            return;
        }
        const double reach = (std::max(a.x, a.y) + mPad) * std::sqrt(f);
        const glm::dvec2 c{e.centreMm};
        const double cs = std::cos(e.angleRad), sn = std::sin(e.angleRad);
        const glm::dvec3 inv2 = 1.0 / (a * a);
        const double lw = z - e.centreMm.z;
        const double minAxis = std::min({a.x, a.y, a.z});
        blendBox(c - reach, c + reach, hu, slice, [&](double x, double y) {
            const double dx = x - c.x, dy = y - c.y;
            const glm::dvec3 l{cs * dx + sn * dy, -sn * dx + cs * dy, lw};
            const double q2 = glm::dot(l * l, inv2);
            if (q2 < 1e-18) {
                return coverage(0, minAxis, halfExtent(glm::dvec3(0, 0, 1)));
            }
            const double q = std::sqrt(q2);
            // To first order the ellipsoid is, along grad q, a sphere of radius 1 / |grad q| whose
            // surface is (q - 1) / |grad q| away.
            const glm::dvec3 g = l * inv2 / q;
            const double gl = glm::length(g);
            const glm::dvec3 n{(cs * g.x - sn * g.y) / gl, (sn * g.x + cs * g.y) / gl, g.z / gl};
            const double radius = 1 / gl;
            const double cover = coverage(q / gl, radius, halfExtent(n));
            // A sphere smaller than the voxel fills only part of it across n too (roughly, in both
            // directions across).
            return radius < mPad ? cover * (radius / mPad) * (radius / mPad) : cover;
        });
    }

    void paintShape(const PhantomCylinder& c, int16_t hu, double z, int16_t* slice) const {
        const double halfLength = 0.5 * (c.zMaxMm - c.zMinMm);
        const double coverZ = coverage(z - 0.5 * (c.zMinMm + c.zMaxMm), halfLength, 0.5 * mSpacing.z);
        if (coverZ <= 0) {
            return;
        }
        const bool hollow = c.innerSemiAxesMm.x > 0 && c.innerSemiAxesMm.y > 0;
        const auto radial = [&](glm::dvec2 d, glm::dvec2 semi) {
            const glm::dvec2 inv2 = 1.0 / (semi * semi);
            const double q2 = glm::dot(d * d, inv2);
            if (q2 < 1e-18) {
                return coverage(0, std::min(semi.x, semi.y), halfExtent(glm::dvec3(1, 0, 0)));
            }
            const double q = std::sqrt(q2);
            const glm::dvec2 g = d * inv2 / q;
            const double gl = glm::length(g);
            return coverage(q / gl, 1 / gl, halfExtent(glm::dvec3(g / gl, 0)));
        };
        const glm::dvec2 reach = c.semiAxesMm + mPadXy;
        blendBox(c.centreMm - reach, c.centreMm + reach, hu, slice, [&](double x, double y) {
            const glm::dvec2 d{x - c.centreMm.x, y - c.centreMm.y};
            double cover = std::min(coverZ, radial(d, c.semiAxesMm));
            if (hollow && cover > 0) {
                cover = std::min(cover, 1 - radial(d, c.innerSemiAxesMm));
            }
            return cover;
        });
    }

    const PhantomAnatomy& mAnatomy;
    glm::ivec3 mDims;
    glm::dvec3 mSpacing;
    double mPad;    // half the voxel's diagonal: no voxel farther than this from a shape is touched
    double mPadXy;  // the same within a slice
    std::vector<double> mXs, mYs;
};

// Gaussian noise, drawn per voxel from a table of 65536 Box-Muller samples already scaled to sigma
// and rounded to whole HU: adding a whole number to the whole-number tissue value rounds exactly as
// rounding the sum would, and one 64-bit hash of (seed, index / 4) picks the entries of four voxels.
// The table keeps libm's transcendental functions (whose last bit can differ between CPUs and libm
// builds) out of the per-voxel path, where they also cost most of the generation time.
class NoiseTable {
  public:
    NoiseTable(uint32_t seed, double sigma)
        : mKey(PhantomRandom::mix(static_cast<uint64_t>(seed) ^ 0x6E6F697365ull)) {
        fill(seed, sigma);
    }

    // The white noise draw of one voxel, in the table's units.
    int draw(std::size_t index) const {
        const uint64_t h = PhantomRandom::hash(mKey, index >> 2);
        return mValues[(h >> (16 * (index & 3))) & 0xFFFF];
    }

  private:
    void fill(uint32_t seed, double sigma) {
        PhantomRandom random(PhantomRandom::mix(static_cast<uint64_t>(seed) ^ 0x7461626C65ull));
        for (std::size_t n = 0; n < mValues.size(); n += 2) {
            double a = 0, b = 0;
            random.gaussianPair(a, b);
            mValues[n] = toHu(sigma * a);
            mValues[n + 1] = toHu(sigma * b);
        }
    }

    static int16_t toHu(double v) {
        return static_cast<int16_t>(std::clamp(std::floor(v + 0.5), -32767.0, 32767.0));
    }

    uint64_t mKey;
    std::array<int16_t, 65536> mValues{};
};

int16_t addClipped(int16_t value, int noise) {
    return static_cast<int16_t>(std::clamp(value + noise, int(PHANTOM_MIN_HU), int(PHANTOM_MAX_HU)));
}

// Adds white noise (the table drawn at sigma) to the voxels [first, first + count), out[0] first.
void addWhiteNoise(const NoiseTable& table, int16_t* out, std::size_t first, std::size_t count) {
    for (std::size_t n = 0; n < count; ++n) {
        out[n] = addClipped(out[n], table.draw(first + n));
    }
}

// Reconstruction-kernel noise (PhantomNoise::Kernel) for one slice of nx * ny voxels whose first is
// voxel index first: the white draws (table drawn at KERNEL_TABLE_SIGMA) filtered by the separable
// binomial [1 4 6 4 1] along x, then y, edges replicated. All in integers, so every machine gets the
// same voxels; the one floating-point step (the scale) is a correctly rounded multiply.
constexpr double KERNEL_TABLE_SIGMA = 1000;
// The filter's gain on the standard deviation of white noise: sqrt(sum of squared taps) per axis,
// sqrt(70) each, so 70 for both.
constexpr double KERNEL_NOISE_GAIN = 70;

void addKernelNoise(const NoiseTable& table, double sigma, int16_t* out, std::size_t first, int nx, int ny) {
    static constexpr std::array<int, 5> TAPS{1, 4, 6, 4, 1};
    const std::size_t count = static_cast<std::size_t>(nx) * ny;
    std::vector<int32_t> white(count), alongX(count);
    for (std::size_t n = 0; n < count; ++n) {
        white[n] = table.draw(first + n);
    }
    const auto at = [](int i, int size) { return std::clamp(i, 0, size - 1); };
    for (int y = 0; y < ny; ++y) {
        const int32_t* row = white.data() + static_cast<std::size_t>(y) * nx;
        for (int x = 0; x < nx; ++x) {
            int32_t sum = 0;
            for (int t = 0; t < 5; ++t) {
                sum += TAPS[t] * row[at(x + t - 2, nx)];
            }
            alongX[static_cast<std::size_t>(y) * nx + x] = sum;
        }
    }
    const double scale = sigma / (KERNEL_TABLE_SIGMA * KERNEL_NOISE_GAIN);
    for (int y = 0; y < ny; ++y) {
        for (int x = 0; x < nx; ++x) {
            int64_t sum = 0;
            for (int t = 0; t < 5; ++t) {
                sum += TAPS[t] * int64_t{alongX[static_cast<std::size_t>(at(y + t - 2, ny)) * nx + x]};
            }
            const std::size_t n = static_cast<std::size_t>(y) * nx + x;
            out[n] = addClipped(out[n], static_cast<int>(std::floor(static_cast<double>(sum) * scale + 0.5)));
        }
    }
}

}  // namespace

Volume makeChestPhantom(const PhantomOptions& options) {
    Volume v;
    v.dims = glm::max(options.dims, glm::ivec3(0));
    v.spacingMm = options.spacingMm;
    for (int a = 0; a < 3; ++a) {
        if (!(std::isfinite(v.spacingMm[a]) && v.spacingMm[a] > 0)) {
            v.spacingMm[a] = 1.0;
        }
    }
    // Volume space is patient space here: this is voxel (0, 0, 0)'s centre.
    v.originLpsMm = (0.5 - glm::dvec3(v.dims) * 0.5) * v.spacingMm;
    v.name = "phantom";
    v.hu.assign(v.voxelCount(), PHANTOM_AIR_HU);
    if (v.hu.empty()) {
        return v;
    }

    // Built once (tens of ms) and shared: it is immutable and the same for every grid and seed.
    static const PhantomAnatomy anatomy;
    const SlicePainter painter(anatomy, v.dims, v.spacingMm);
    const double sigma = std::isfinite(options.noiseHu) ? std::max(0.0, options.noiseHu) : 0.0;
    const bool kernel = options.noise == PhantomNoise::Kernel;
    const auto noise =
        sigma > 0 ? std::make_unique<NoiseTable>(options.seed, kernel ? KERNEL_TABLE_SIGMA : sigma) : nullptr;
    const std::size_t sliceVoxels = static_cast<std::size_t>(v.dims.x) * v.dims.y;

    const auto paintSlices = [&](int k0, int k1) {
        for (int k = k0; k < k1; ++k) {
            const std::size_t first = static_cast<std::size_t>(k) * sliceVoxels;
            painter.paint(k, v.hu.data() + first);
            if (noise && kernel) {
                addKernelNoise(*noise, sigma, v.hu.data() + first, first, v.dims.x, v.dims.y);
            } else if (noise) {
                addWhiteNoise(*noise, v.hu.data() + first, first, sliceVoxels);
            }
        }
    };

    // Two threads on disjoint slabs of slices; every voxel is a function of its index alone, so the
    // split cannot change the result.
    const bool split =
        v.voxelCount() >= (std::size_t(1) << 20) && v.dims.z >= 2 && std::thread::hardware_concurrency() >= 2;
    if (split) {
        const int mid = v.dims.z / 2;
        std::thread upper;
        try {
            upper = std::thread(paintSlices, mid, v.dims.z);
        } catch (const std::system_error&) {
            // No thread to be had: paint the upper half here too, the result is the same.
            paintSlices(mid, v.dims.z);
        }
        paintSlices(0, mid);
        if (upper.joinable()) {
            upper.join();
        }
    } else {
        paintSlices(0, v.dims.z);
    }
    return v;
}

}  // namespace slabcast::volume
