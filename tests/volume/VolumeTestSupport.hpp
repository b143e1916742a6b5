#pragma once
// Helpers shared by the loader tests: a temporary folder, a small "truth" volume in the canonical
// grid with a distinct value in every voxel, and the same voxels laid out in any file order
// (permuted and flipped axes) as a FileGrid, which the format writers below turn into files.

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/glm.hpp>

#include "volume/Orientation.hpp"
#include "volume/Volume.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::volume::test {

class TempDir {
  public:
    TempDir() {
        std::random_device rd;
        const auto base = std::filesystem::temp_directory_path();
        for (int attempt = 0; attempt < 100; ++attempt) {
            mPath = base / ("slabcast-volume-test-" + std::to_string(rd()));
            if (std::filesystem::create_directory(mPath)) {
                return;
            }
        }
        throw std::runtime_error("cannot create a temporary folder");
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(mPath, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    const std::filesystem::path& path() const { return mPath; }
    std::string operator/(const std::string& name) const { return (mPath / name).string(); }

  private:
    std::filesystem::path mPath;
};

// Every voxel distinct (within int16) and negative HU present: i + 7 j + 53 k - 1000.
inline Volume makeTruth(glm::ivec3 dims = {5, 4, 3}, glm::dvec3 spacingMm = {0.7, 0.9, 2.5},
                        glm::dvec3 originLpsMm = {-12.5, 30.25, -80.0}) {
    Volume v;
    v.dims = dims;
    v.spacingMm = spacingMm;
    v.originLpsMm = originLpsMm;
    v.hu.resize(v.voxelCount());
    for (int k = 0; k < dims.z; ++k) {
        for (int j = 0; j < dims.y; ++j) {
            for (int i = 0; i < dims.x; ++i) {
                v.hu[v.index(i, j, k)] = static_cast<int16_t>(i + 7 * j + 53 * k - 1000);
            }
        }
    }
    return v;
}

// The truth the file formats' every-voxel-order round trips write: odd sizes, spacings that differ on
// each axis and an origin off zero, so that a swapped or reversed axis cannot come back unnoticed.
inline Volume voxelOrderTruth() {
    return makeTruth({4, 3, 5}, {0.75, 0.5, 2.0}, {-10.0, 20.0, -30.5});
}

// A file order: file axis a runs along canonical axis `axis[a]`, backwards when `reversed[a]`.
struct FileLayout {
    std::array<int, 3> axis{0, 1, 2};
    std::array<bool, 3> reversed{false, false, false};
};

// The truth's voxels in the layout's order, with the LPS step of each file axis and the LPS position
// of the file's first voxel: what a correct writer of that layout would put in the file.
inline FileGrid layOut(const Volume& truth, const FileLayout& layout) {
    FileGrid g;
    g.originLpsMm = truth.originLpsMm;
    for (int a = 0; a < 3; ++a) {
        const int c = layout.axis[a];
        g.dims[a] = truth.dims[c];
        glm::dvec3 step(0.0);
        step[c] = truth.spacingMm[c] * (layout.reversed[a] ? -1.0 : 1.0);
        g.stepLpsMm[a] = step;
        if (layout.reversed[a]) {
            g.originLpsMm[c] += (truth.dims[c] - 1) * truth.spacingMm[c];
        }
    }
    g.hu.resize(truth.voxelCount());
    std::size_t n = 0;
    for (int z = 0; z < g.dims.z; ++z) {
        for (int y = 0; y < g.dims.y; ++y) {
            for (int x = 0; x < g.dims.x; ++x) {
                const glm::ivec3 f{x, y, z};
                glm::ivec3 c{0};
                for (int a = 0; a < 3; ++a) {
                    c[layout.axis[a]] = layout.reversed[a] ? g.dims[a] - 1 - f[a] : f[a];
                }
                g.hu[n++] = truth.at(c.x, c.y, c.z);
            }
        }
    }
    return g;
}

// Every permutation and flip of the three axes: 48 layouts.
inline std::vector<FileLayout> allLayouts() {
    std::vector<FileLayout> out;
    std::array<int, 3> perm{0, 1, 2};
    do {
        for (int flips = 0; flips < 8; ++flips) {
            out.push_back({perm, {(flips & 1) != 0, (flips & 2) != 0, (flips & 4) != 0}});
        }
    } while (std::next_permutation(perm.begin(), perm.end()));
    return out;
}

inline void expectSameGrid(const Volume& expected, const Volume& actual, double mmTolerance = 1e-4) {
    ASSERT_EQ(expected.dims, actual.dims);
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(expected.spacingMm[a], actual.spacingMm[a], mmTolerance) << "spacing axis " << a;
        EXPECT_NEAR(expected.originLpsMm[a], actual.originLpsMm[a], mmTolerance) << "origin axis " << a;
    }
    ASSERT_EQ(expected.hu.size(), actual.hu.size());
    std::size_t differing = 0;
    for (std::size_t n = 0; n < expected.hu.size(); ++n) {
        differing += expected.hu[n] != actual.hu[n] ? 1 : 0;
    }
    EXPECT_EQ(differing, 0u) << "voxels differ";
}

// Loads a source that must hold `truth`'s voxels on its grid (expectSameGrid).
inline void expectLoadsAs(const Volume& truth, const std::string& source, const LoadOptions& options = {}) {
    auto v = loadVolume(source, options);
    ASSERT_TRUE(v) << source << ": " << v.error().message;
    expectSameGrid(truth, **v);
}

// Load options whose warnings go into `warnings`.
inline LoadOptions warningsInto(std::vector<std::string>& warnings) {
    LoadOptions o;
    o.warn = [&warnings](const std::string& m) { warnings.push_back(m); };
    return o;
}

// Loads a source that must load with one warning, which names `mention`: the volume, or null (and a
// test failure) when it does not load.
inline std::shared_ptr<const Volume> loadWithOneWarning(const std::string& source,
                                                        const std::string& mention) {
    std::vector<std::string> warnings;
    auto v = loadVolume(source, warningsInto(warnings));
    if (!v) {
        ADD_FAILURE() << source << ": " << v.error().message;
        return nullptr;
    }
    EXPECT_EQ(warnings.size(), 1u);
    EXPECT_TRUE(!warnings.empty() && warnings[0].find(mention) != std::string::npos)
        << (warnings.empty() ? std::string("no warning") : warnings[0]);
    return *v;
}

// Loads a source that must fail with `code`, with a message that names each of `mentions`.
inline void expectLoadError(const std::string& source, proto::ErrorCode code,
                            const std::vector<std::string>& mentions, const LoadOptions& options = {}) {
    auto v = loadVolume(source, options);
    ASSERT_FALSE(v) << source << " loaded";
    EXPECT_EQ(v.error().code, code) << v.error().message;
    for (const auto& mention : mentions) {
        EXPECT_NE(v.error().message.find(mention), std::string::npos) << v.error().message;
    }
}

}  // namespace slabcast::volume::test
