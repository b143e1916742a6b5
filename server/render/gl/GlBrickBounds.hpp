#pragma once
// The GL renderer's brick skip (RenderOptions::brickSkip, issue 25 part 2): per brick of 16x16x8
// voxels (and the next voxel along each axis, which a sample whose cell starts in the brick reads),
// the greatest and least texel of the R16 unorm volume, as an RG32F 3D texture the cast shader
// fetches once a sample. A mip ray skips a sample whose brick's greatest texel is at most its
// maximum so far (minip: least at least its minimum): a filtered sample is a convex combination of
// its cell's texels, so the skipped sample could not have changed the result, and the image is the
// same bits. The bounds are widened by a few float ulps against any difference in the driver's
// unorm-to-float conversion.

#include <glm/glm.hpp>

#include "render/gl/GlFunctions.hpp"
#include "slabcast/proto/Result.hpp"
#include "volume/Volume.hpp"

namespace slabcast::render::gl {

constexpr int BRICK_XY = 16, BRICK_Z = 8;

// The bricks' count along each axis.
glm::ivec3 brickCounts(glm::ivec3 dims);

// Uploads the volume's brick bounds (R16 texels: hu + 32768) into a new texture on texture unit 2
// (the cast binds it there); its name, or the GL error.
proto::Result<GLuint> uploadBrickBounds(const GlFunctions& gl, const volume::Volume& volume);

}  // namespace slabcast::render::gl
