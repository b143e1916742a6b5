#pragma once
// Per slice, the least and greatest voxel of each TILE x TILE tile of voxels: bounds on every sample
// that a box of voxels can give, since a trilinear sample is a convex combination of its eight
// voxels (the kernel's window culling and brick skip, CastPlan::cullTiles). Built once per volume,
// at load (CpuRenderer::addVolume), in one pass over the voxels.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace slabcast::render::cpu {

class TileExtremes {
  public:
    static constexpr int TILE_SHIFT = 3;  // 8 x 8 voxels: 1/32 of the volume's bytes for both bounds

    TileExtremes(const int16_t* voxels, int nx, int ny, int nz);

    // The least (greatest) voxel of slices [k0, k1] within voxels [i0, i1] x [j0, j1], rounded out
    // to whole tiles; every index within the volume, lo <= hi.
    int least(int i0, int i1, int j0, int j1, int k0, int k1) const {
        return over(mLeast, i0, i1, j0, j1, k0, k1, INT16_MAX,
                    [](int16_t a, int16_t b) { return a < b ? a : b; });
    }
    int greatest(int i0, int i1, int j0, int j1, int k0, int k1) const {
        return over(mGreatest, i0, i1, j0, j1, k0, k1, INT16_MIN,
                    [](int16_t a, int16_t b) { return a > b ? a : b; });
    }

    // The share of the tiles of slices [k0, k1] that a window hides whole: greatest voxel at or below
    // bottom (all shown as 0) or least at or above top (all shown at full scale).
    double hiddenShare(int k0, int k1, float bottom, float top) const;

    int tilesX() const { return mTilesX; }

    // A map of bounds for the kernel's per-lane tests: out[(ty - ty0) (tx1 - tx0 + 1) + tx - tx0] is
    // the greatest voxel of tile (tx, ty) over slices [k0, k1], plus margin (greatest), or the least
    // minus margin; tiles within the grid.
    // foldRows: one row, out[tx - tx0], the extreme over tiles [ty0, ty1] as well.
    void tileBounds(bool greatest, int tx0, int tx1, int ty0, int ty1, int k0, int k1, float margin,
                    float* out, bool foldRows = false) const;

  private:
    // Inline: the kernel asks once a vector and pass.
    template <class Pick>
    int over(const std::vector<int16_t>& tiles, int i0, int i1, int j0, int j1, int k0, int k1, int16_t start,
             Pick pick) const {
        const int tx0 = i0 >> TILE_SHIFT, tx1 = i1 >> TILE_SHIFT, ty0 = j0 >> TILE_SHIFT,
                  ty1 = j1 >> TILE_SHIFT;
        int16_t result = start;
        for (int k = k0; k <= k1; ++k) {
            for (int ty = ty0; ty <= ty1; ++ty) {
                const int16_t* row = &tiles[(static_cast<std::size_t>(k) * mTilesY + ty) * mTilesX];
                for (int tx = tx0; tx <= tx1; ++tx) {
                    result = pick(result, row[tx]);
                }
            }
        }
        return result;
    }

    int mTilesX = 0, mTilesY = 0;
    std::vector<int16_t> mLeast, mGreatest;  // slices x tiles in y x tiles in x
};

}  // namespace slabcast::render::cpu
