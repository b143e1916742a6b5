#include "render/gl/GlBrickBounds.hpp"

#include <algorithm>
#include <limits>
#include <vector>

namespace slabcast::render::gl {

namespace {

// Wider than any driver's unorm16 conversion differs from hu / 65535 (ulp 6e-8 below 1).
constexpr float TEXEL_MARGIN = 1.0e-6f;

}  // namespace

glm::ivec3 brickCounts(glm::ivec3 dims) {
    return {(dims.x + BRICK_XY - 1) / BRICK_XY, (dims.y + BRICK_XY - 1) / BRICK_XY,
            (dims.z + BRICK_Z - 1) / BRICK_Z};
}

proto::Result<GLuint> uploadBrickBounds(const GlFunctions& gl, const volume::Volume& v) {
    const glm::ivec3 n = brickCounts(v.dims);
    const std::size_t bricks = static_cast<std::size_t>(n.x) * n.y * n.z;
    std::vector<int16_t> hi(bricks, std::numeric_limits<int16_t>::min());
    std::vector<int16_t> lo(bricks, std::numeric_limits<int16_t>::max());
    // Each voxel bounds its own brick and, on a brick's first row, column or slice, the brick
    // before it too (whose last cells read it as their +1 neighbour).
    for (int z = 0; z < v.dims.z; ++z) {
        const int bz = z / BRICK_Z, bz0 = z % BRICK_Z == 0 && bz > 0 ? bz - 1 : bz;
        for (int y = 0; y < v.dims.y; ++y) {
            const int by = y / BRICK_XY, by0 = y % BRICK_XY == 0 && by > 0 ? by - 1 : by;
            for (int x = 0; x < v.dims.x; ++x) {
                const int bx = x / BRICK_XY, bx0 = x % BRICK_XY == 0 && bx > 0 ? bx - 1 : bx;
                const int16_t h = v.at(x, y, z);
                for (int k = bz0; k <= bz; ++k) {
                    for (int j = by0; j <= by; ++j) {
                        for (int i = bx0; i <= bx; ++i) {
                            const std::size_t at = (static_cast<std::size_t>(k) * n.y + j) * n.x + i;
                            hi[at] = std::max(hi[at], h);
                            lo[at] = std::min(lo[at], h);
                        }
                    }
                }
            }
        }
    }
    std::vector<float> texels(2 * bricks);
    for (std::size_t b = 0; b < bricks; ++b) {
        texels[2 * b] = (static_cast<float>(hi[b]) + 32768.0f) / 65535.0f + TEXEL_MARGIN;
        texels[2 * b + 1] = (static_cast<float>(lo[b]) + 32768.0f) / 65535.0f - TEXEL_MARGIN;
    }
    GLuint texture = 0;
    gl.GenTextures(1, &texture);
    gl.ActiveTexture(GL_TEXTURE2);
    gl.BindTexture(GL_TEXTURE_3D, texture);
    for (const GLenum p : {GL_TEXTURE_MIN_FILTER, GL_TEXTURE_MAG_FILTER}) {
        gl.TexParameteri(GL_TEXTURE_3D, p, GL_NEAREST);
    }
    for (const GLenum p : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R}) {
        gl.TexParameteri(GL_TEXTURE_3D, p, GL_CLAMP_TO_EDGE);
    }
    gl.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_BASE_LEVEL, 0);
    gl.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAX_LEVEL, 0);
    gl.TexImage3D(GL_TEXTURE_3D, 0, GL_RG32F, n.x, n.y, n.z, 0, GL_RG, GL_FLOAT, texels.data());
    gl.ActiveTexture(GL_TEXTURE0);
    if (const GLenum e = gl.GetError(); e != GL_NO_ERROR) {
        gl.DeleteTextures(1, &texture);
        return proto::makeError(proto::ErrorCode::BackendError,
                                "glTexImage3D(brick bounds): " + glErrorName(e));
    }
    return texture;
}

}  // namespace slabcast::render::gl
