// The built-in chest phantom: its grid, determinism, tissue values at known points, nodules, noise,
// and degenerate grids. Volumes are small (at most about 1M voxels) so the whole file runs in seconds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "volume/ChestPhantom.hpp"
#include "volume/PhantomAnatomy.hpp"

using namespace slabcast::volume;

namespace {

// The default box (358.4 x 358.4 x 250 mm) sampled by a coarser grid.
PhantomOptions boxOptions(glm::ivec3 dims, double noiseHu = 0, uint32_t seed = 1) {
    PhantomOptions o;
    o.dims = dims;
    o.spacingMm = glm::dvec3(358.4, 358.4, 250.0) / glm::dvec3(dims);
    o.noiseHu = noiseHu;
    o.seed = seed;
    return o;
}

glm::ivec3 nearestVoxel(const Volume& v, glm::dvec3 pMm) {
    const glm::dvec3 c = pMm / v.spacingMm + glm::dvec3(v.dims) * 0.5 - 0.5;
    return glm::clamp(glm::ivec3(glm::round(c)), glm::ivec3(0), v.dims - 1);
}

int16_t sampleAt(const Volume& v, glm::dvec3 pMm) {
    const glm::ivec3 i = nearestVoxel(v, pMm);
    return v.at(i.x, i.y, i.z);
}

// Mean over the (2r+1)^3 voxels around the voxel nearest pMm.
double meanAround(const Volume& v, glm::dvec3 pMm, int r) {
    const glm::ivec3 c = nearestVoxel(v, pMm);
    double sum = 0;
    int n = 0;
    for (int k = std::max(0, c.z - r); k <= std::min(v.dims.z - 1, c.z + r); ++k) {
        for (int j = std::max(0, c.y - r); j <= std::min(v.dims.y - 1, c.y + r); ++j) {
            for (int i = std::max(0, c.x - r); i <= std::min(v.dims.x - 1, c.x + r); ++i) {
                sum += v.at(i, j, k);
                ++n;
            }
        }
    }
    return sum / n;
}

// FNV-1a over the values (not the bytes, so it does not depend on the host's byte order).
uint64_t fnv1a(const std::vector<int16_t>& values) {
    uint64_t h = 0xCBF29CE484222325ull;
    for (const int16_t value : values) {
        const auto u = static_cast<uint16_t>(value);
        for (const uint8_t byte : {static_cast<uint8_t>(u & 0xFF), static_cast<uint8_t>(u >> 8)}) {
            h = (h ^ byte) * 0x100000001B3ull;
        }
    }
    return h;
}

double mean(const std::vector<int16_t>& values) {
    double sum = 0;
    for (const int16_t value : values) {
        sum += value;
    }
    return sum / static_cast<double>(values.size());
}

}  // namespace

TEST(ChestPhantom, DefaultsAreThePapersLungScreeningGrid) {
    const PhantomOptions o;
    EXPECT_EQ(o.dims, glm::ivec3(512, 512, 100));
    EXPECT_EQ(o.spacingMm, glm::dvec3(0.7, 0.7, 2.5));
    EXPECT_GT(o.noiseHu, 0);
}

TEST(ChestPhantom, HasTheRequestedShapeSpacingAndOrigin) {
    PhantomOptions o;
    o.dims = {40, 30, 8};
    o.spacingMm = {9.0, 12.0, 31.25};
    const Volume v = makeChestPhantom(o);
    EXPECT_EQ(v.dims, o.dims);
    EXPECT_EQ(v.spacingMm, o.spacingMm);
    EXPECT_EQ(v.voxelCount(), 40u * 30u * 8u);
    ASSERT_EQ(v.hu.size(), v.voxelCount());
    // Volume space is patient space: the origin is voxel (0, 0, 0)'s centre.
    EXPECT_EQ(v.originLpsMm, glm::dvec3(-175.5, -174.0, -109.375));
    EXPECT_EQ(v.name, "phantom");
    EXPECT_EQ(v.modality, "CT");
}

TEST(ChestPhantom, SameOptionsGiveIdenticalVoxels) {
    const PhantomOptions o = boxOptions({48, 40, 12}, 20, 7);
    EXPECT_EQ(makeChestPhantom(o).hu, makeChestPhantom(o).hu);

    // 128 x 128 x 64 is 2^20 voxels, the size from which generation splits across threads, so this also
    // pins the threaded path. The hash changes only when the phantom is changed on purpose: then
    // update it here, and say so in the commit.
    const Volume v = makeChestPhantom(boxOptions({128, 128, 64}, 20, 1));
    EXPECT_EQ(fnv1a(v.hu), 0xf845732cfb2eb1f4ull) << std::hex << fnv1a(v.hu);
}

TEST(ChestPhantom, SeedChangesTheNoiseButNotTheAnatomy) {
    const glm::ivec3 dims{64, 64, 20};
    const Volume clean1 = makeChestPhantom(boxOptions(dims, 0, 1));
    const Volume clean2 = makeChestPhantom(boxOptions(dims, 0, 2));
    EXPECT_EQ(clean1.hu, clean2.hu) << "the anatomy must not depend on the seed";

    const Volume noisy1 = makeChestPhantom(boxOptions(dims, 20, 1));
    const Volume noisy2 = makeChestPhantom(boxOptions(dims, 20, 2));
    std::size_t differ = 0;
    for (std::size_t n = 0; n < noisy1.hu.size(); ++n) {
        differ += noisy1.hu[n] != noisy2.hu[n] ? 1 : 0;
    }
    EXPECT_GT(differ, noisy1.hu.size() * 8 / 10);
    // Zero-mean noise: the means agree with each other and with the noise-free volume. Air clipped at
    // -1024 biases the mean up by a little, the same for every seed.
    EXPECT_NEAR(mean(noisy1.hu), mean(noisy2.hu), 0.3);
    EXPECT_NEAR(mean(noisy1.hu), mean(clean1.hu), 2.0);
}

TEST(ChestPhantom, NoiseHasTheRequestedStandardDeviation) {
    for (const double sigma : {5.0, 20.0, 60.0}) {
        const glm::ivec3 dims{128, 128, 50};
        const Volume clean = makeChestPhantom(boxOptions(dims, 0));
        const Volume noisy = makeChestPhantom(boxOptions(dims, sigma));
        // Where the clean value is well inside the CT range, noise is added unclipped.
        double sum = 0, sum2 = 0;
        std::size_t n = 0;
        for (std::size_t q = 0; q < clean.hu.size(); ++q) {
            if (clean.hu[q] > -700 && clean.hu[q] < 2000) {
                const double d = noisy.hu[q] - clean.hu[q];
                sum += d;
                sum2 += d * d;
                ++n;
            }
        }
        ASSERT_GT(n, 100000u);
        const double m = sum / n;
        EXPECT_NEAR(m, 0.0, 0.05 * sigma) << sigma;
        EXPECT_NEAR(std::sqrt(sum2 / n - m * m), sigma, 0.03 * sigma) << sigma;
    }
}

// Kernel noise: the same standard deviation as white noise, correlated with its in-plane neighbours as
// the binomial filter predicts (for taps b, the lag-1 correlation per axis is sum b_i b_(i+1) / sum b_i^2
// = 56 / 70 = 0.8), and still independent between slices. White noise's lag-1 correlation is 0.
TEST(ChestPhantom, KernelNoiseIsCorrelatedInPlaneOnly) {
    const glm::ivec3 dims{128, 128, 40};
    const Volume clean = makeChestPhantom(boxOptions(dims, 0));
    for (const PhantomNoise kind : {PhantomNoise::White, PhantomNoise::Kernel}) {
        PhantomOptions o = boxOptions(dims, 20);
        o.noise = kind;
        const Volume noisy = makeChestPhantom(o);
        EXPECT_EQ(noisy.hu, makeChestPhantom(o).hu) << "deterministic";
        const auto d = [&](int x, int y, int z) {
            const std::size_t q = (static_cast<std::size_t>(z) * dims.y + y) * dims.x + x;
            return double(noisy.hu[q]) - clean.hu[q];
        };
        const auto inside = [&](int x, int y, int z) {
            const std::size_t q = (static_cast<std::size_t>(z) * dims.y + y) * dims.x + x;
            return clean.hu[q] > -700 && clean.hu[q] < 2000;
        };
        double s00 = 0, sx = 0, sz = 0;
        std::size_t n = 0;
        for (int z = 0; z + 1 < dims.z; ++z) {
            for (int y = 0; y < dims.y; ++y) {
                for (int x = 0; x + 1 < dims.x; ++x) {
                    if (inside(x, y, z) && inside(x + 1, y, z) && inside(x, y, z + 1)) {
                        s00 += d(x, y, z) * d(x, y, z);
                        sx += d(x, y, z) * d(x + 1, y, z);
                        sz += d(x, y, z) * d(x, y, z + 1);
                        ++n;
                    }
                }
            }
        }
        ASSERT_GT(n, 50000u);
        const bool kernel = kind == PhantomNoise::Kernel;
        EXPECT_NEAR(std::sqrt(s00 / n), 20.0, 0.6) << kernel;
        EXPECT_NEAR(sx / s00, kernel ? 0.8 : 0.0, 0.05) << kernel;
        EXPECT_NEAR(sz / s00, 0.0, 0.05) << kernel;
    }
}

TEST(ChestPhantom, TissuesHaveTheirValuesAtKnownPoints) {
    const glm::ivec3 dims{128, 128, 50};
    const Volume clean = makeChestPhantom(boxOptions(dims, 0));
    const Volume noisy = makeChestPhantom(boxOptions(dims, 20));
    for (const PhantomLandmark& l : phantomLandmarks()) {
        EXPECT_NEAR(sampleAt(clean, l.pointMm), l.hu, l.toleranceHu) << l.name;
        // With noise, the mean of 27 voxels stays within 4 sigma / sqrt(27) of the clean mean (air is
        // clipped at -1024, which raises its mean by about 1 HU).
        EXPECT_NEAR(meanAround(noisy, l.pointMm, 1), meanAround(clean, l.pointMm, 1),
                    4 * 20 / std::sqrt(27.0) + 3)
            << l.name;
    }
    const auto landmark = [](const std::string& name) {
        for (const PhantomLandmark& l : phantomLandmarks()) {
            if (l.name == name) {
                return l;
            }
        }
        ADD_FAILURE() << "no landmark " << name;
        return PhantomLandmark{};
    };
    // The ranges the brief asks for, whatever the constants say.
    EXPECT_EQ(sampleAt(clean, landmark("air").pointMm), -1000);
    EXPECT_NEAR(sampleAt(clean, landmark("right lung").pointMm), -850, 20);
    EXPECT_NEAR(sampleAt(clean, landmark("left lung").pointMm), -850, 20);
    EXPECT_NEAR(sampleAt(clean, landmark("subcutaneous fat").pointMm), -100, 20);
    EXPECT_NEAR(sampleAt(clean, landmark("heart").pointMm), 40, 15);
    EXPECT_GT(sampleAt(clean, landmark("vertebral body").pointMm), 400);
    EXPECT_GT(sampleAt(clean, landmark("sternum").pointMm), 400);
    EXPECT_EQ(sampleAt(clean, landmark("trachea").pointMm), -1000);
}

TEST(ChestPhantom, FollowsTheVolumeAxes) {
    // i runs to the patient's left, j to posterior, k to superior.
    const Volume v = makeChestPhantom(boxOptions({128, 128, 50}));
    const auto voxelOf = [&](const std::string& name) {
        for (const PhantomLandmark& l : phantomLandmarks()) {
            if (l.name == name) {
                return nearestVoxel(v, l.pointMm);
            }
        }
        return glm::ivec3(-1);
    };
    EXPECT_LT(voxelOf("liver").x, 64) << "the liver is on the patient's right, at small i";
    EXPECT_GT(voxelOf("heart").x, 64) << "the heart leans to the patient's left";
    EXPECT_LT(voxelOf("sternum").y, 64) << "the sternum is anterior, at small j";
    EXPECT_GT(voxelOf("vertebral body").y, 64) << "the spine is posterior";
    EXPECT_GT(voxelOf("trachea").z, voxelOf("liver").z) << "the trachea is superior to the liver";
}

TEST(ChestPhantom, VertebralCortexIsBrighterThanItsCore) {
    // A full-resolution 10 mm slab about z = 0, which cuts a vertebral body.
    PhantomOptions o;
    o.dims = {512, 512, 4};
    o.noiseHu = 0;
    const Volume v = makeChestPhantom(o);
    const int j = nearestVoxel(v, {0, 45, 0}).y;
    const int k = 0;  // z = -3.75 mm, inside the body of the vertebra centred at z = -10
    int16_t peak = std::numeric_limits<int16_t>::min();
    for (int i = 0; i < v.dims.x; ++i) {
        peak = std::max(peak, v.at(i, j, k));
    }
    const int16_t core = v.at(nearestVoxel(v, {0, 45, 0}).x, j, k);
    EXPECT_GE(core, 400);
    EXPECT_LE(core, 600);
    EXPECT_GE(peak, 900);
    EXPECT_LE(peak, 1000);
}

TEST(ChestPhantom, ValuesStayInTheCtRange) {
    const Volume v = makeChestPhantom(boxOptions({32, 32, 8}, 3000));
    const auto [lo, hi] = std::minmax_element(v.hu.begin(), v.hu.end());
    EXPECT_EQ(*lo, PHANTOM_MIN_HU);
    EXPECT_EQ(*hi, PHANTOM_MAX_HU);
    const Volume quiet = makeChestPhantom(boxOptions({32, 32, 8}, 20));
    for (const int16_t value : quiet.hu) {
        ASSERT_GE(value, PHANTOM_MIN_HU);
        ASSERT_LE(value, PHANTOM_MAX_HU);
    }
}

TEST(ChestPhantom, NodulesAreInTheLungsAtTheirStatedPositions) {
    const std::vector<PhantomNodule>& nodules = phantomNodules();
    ASSERT_GE(nodules.size(), 6u);
    double smallest = 1e9, largest = 0;
    int right = 0, left = 0;
    const PhantomAnatomy anatomy;
    for (const PhantomNodule& n : nodules) {
        smallest = std::min(smallest, n.diameterMm);
        largest = std::max(largest, n.diameterMm);
        (n.centreMm.x < 0 ? right : left) += 1;
        EXPECT_GE(n.hu, 30);
        EXPECT_LE(n.hu, 80);
        // Each sphere lies inside the lung's outline, 2 mm clear of its edges.
        const double r = n.diameterMm / 2 + 2;
        for (const glm::dvec3 d : {glm::dvec3(1, 0, 0), glm::dvec3(-1, 0, 0), glm::dvec3(0, 1, 0),
                                   glm::dvec3(0, -1, 0), glm::dvec3(0, 0, 1), glm::dvec3(0, 0, -1)}) {
            EXPECT_TRUE(anatomy.isLung(n.centreMm + r * d)) << n.diameterMm << " mm nodule";
        }
    }
    EXPECT_EQ(smallest, 3.0);
    EXPECT_EQ(largest, 20.0);
    EXPECT_GT(right, 1);
    EXPECT_GT(left, 1);

    // Every nodule shows at 1.4 x 1.4 x 2.5 mm: those of 8 mm and more reach their value at the centre,
    // 5 and 6 mm ones nearly, the smaller ones (about a slice thick) at least half their contrast.
    PhantomOptions o;
    o.noiseHu = 0;
    o.dims = {256, 256, 100};
    o.spacingMm = {1.4, 1.4, 2.5};
    const Volume v = makeChestPhantom(o);
    for (const PhantomNodule& n : nodules) {
        const int16_t centre = sampleAt(v, n.centreMm);
        if (n.diameterMm >= 8) {
            EXPECT_EQ(centre, n.hu) << n.diameterMm << " mm nodule";
        } else if (n.diameterMm >= 5) {
            EXPECT_NEAR(centre, n.hu, 0.1 * (n.hu - PHANTOM_LUNG_HU)) << n.diameterMm << " mm nodule";
        } else {
            EXPECT_GT(centre, (PHANTOM_LUNG_HU + n.hu) / 2 - 100) << n.diameterMm << " mm nodule";
        }
        // Mostly lung (a vessel may cross) on a ring 6 mm beyond its edge in the axial plane.
        std::vector<int16_t> ring;
        for (int a = 0; a < 12; ++a) {
            const double angle = a * 3.141592653589793 / 6, r = n.diameterMm / 2 + 6;
            ring.push_back(sampleAt(v, n.centreMm + glm::dvec3(r * std::cos(angle), r * std::sin(angle), 0)));
        }
        std::nth_element(ring.begin(), ring.begin() + 6, ring.end());
        EXPECT_LT(ring[6], -700) << n.diameterMm << " mm nodule";
    }
}

TEST(ChestPhantom, AnatomyIsTheSameAtAnyResolution) {
    const Volume coarse = makeChestPhantom(boxOptions({96, 96, 40}));
    const Volume fine = makeChestPhantom(boxOptions({192, 192, 80}));
    EXPECT_NEAR(mean(coarse.hu), mean(fine.hu), 15.0);
    for (const PhantomLandmark& l : phantomLandmarks()) {
        EXPECT_NEAR(sampleAt(coarse, l.pointMm), sampleAt(fine, l.pointMm), l.toleranceHu + 2) << l.name;
    }
    // A cropped box (same spacing, fewer voxels) shows the same patient about the same centre.
    PhantomOptions crop = boxOptions({192, 192, 80});
    crop.dims = {96, 96, 40};
    const Volume centre = makeChestPhantom(crop);
    for (int k = 0; k < 40; k += 13) {
        for (int j = 0; j < 96; j += 7) {
            for (int i = 0; i < 96; i += 5) {
                ASSERT_EQ(centre.at(i, j, k), fine.at(i + 48, j + 48, k + 20)) << i << " " << j << " " << k;
            }
        }
    }
}

TEST(ChestPhantom, TinyAndDegenerateGridsWork) {
    for (const glm::ivec3 dims : {glm::ivec3(1, 1, 1), glm::ivec3(2, 2, 2), glm::ivec3(1, 1, 9),
                                  glm::ivec3(3, 1, 2), glm::ivec3(1, 7, 1)}) {
        for (const glm::dvec3 spacing : {glm::dvec3(0.7, 0.7, 2.5), glm::dvec3(358.4, 358.4, 250.0)}) {
            PhantomOptions o;
            o.dims = dims;
            o.spacingMm = spacing;
            const Volume v = makeChestPhantom(o);
            ASSERT_EQ(v.hu.size(), static_cast<std::size_t>(dims.x) * dims.y * dims.z);
            for (const int16_t value : v.hu) {
                EXPECT_GE(value, PHANTOM_MIN_HU);
                EXPECT_LE(value, PHANTOM_MAX_HU);
            }
        }
    }
    // A 1 x 1 x 1 grid of default spacing samples the centre of the chest: the mediastinum's fat.
    PhantomOptions one;
    one.dims = {1, 1, 1};
    one.noiseHu = 0;
    EXPECT_EQ(makeChestPhantom(one).hu.size(), 1u);

    // Empty and negative sizes give an empty volume; unusable spacings become 1 mm.
    for (const glm::ivec3 dims : {glm::ivec3(0, 4, 4), glm::ivec3(4, 0, 4), glm::ivec3(-3, 4, 4)}) {
        PhantomOptions o;
        o.dims = dims;
        const Volume v = makeChestPhantom(o);
        EXPECT_EQ(v.voxelCount(), 0u);
        EXPECT_TRUE(v.hu.empty());
    }
    PhantomOptions bad;
    bad.dims = {4, 4, 4};
    bad.spacingMm = {0.0, -2.0, std::numeric_limits<double>::quiet_NaN()};
    bad.noiseHu = std::numeric_limits<double>::quiet_NaN();
    const Volume v = makeChestPhantom(bad);
    EXPECT_EQ(v.spacingMm, glm::dvec3(1.0));
    EXPECT_EQ(v.hu.size(), 64u);
}

TEST(PhantomAnatomy, GrowsVesselAndAirwayTreesDeterministically) {
    const PhantomAnatomy a, b;
    EXPECT_GT(a.vesselSegmentCount(), 5000u);
    EXPECT_GT(a.airwaySegmentCount(), 20u);
    EXPECT_EQ(a.vesselSegmentCount(), b.vesselSegmentCount());
    EXPECT_EQ(a.shapes().size(), b.shapes().size());
    // The background's row path and point path agree.
    std::vector<double> xs;
    for (double x = -179; x <= 179; x += 3.7) {
        xs.push_back(x);
    }
    std::vector<int16_t> row(xs.size());
    for (const double z : {-120.0, -60.0, 0.0, 60.0, 118.0}) {
        for (double y = -179; y <= 179; y += 4.3) {
            a.backgroundRow(y, z, xs.data(), static_cast<int>(xs.size()), row.data());
            for (std::size_t n = 0; n < xs.size(); ++n) {
                ASSERT_EQ(row[n], a.backgroundHu(xs[n], y, z)) << xs[n] << " " << y << " " << z;
            }
        }
    }
}
