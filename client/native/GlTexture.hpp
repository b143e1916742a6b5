#pragma once
// The 2D textures the presenters upload images into and draw from: edges clamped (a quad's border
// samples its own edge, never the far side), filtered by `filter`: GL_NEAREST for the overlay's
// text, which is drawn at its own size, GL_LINEAR for the eyes, which are scaled to the window.
// Main thread (the window's context); the texture is left bound.

#include "GlApi.hpp"

namespace slabcast::viewer {

inline GLuint newClampedTexture(const GlApi& gl, GLint filter) {
    GLuint texture = 0;
    gl.GenTextures(1, &texture);
    gl.BindTexture(GL_TEXTURE_2D, texture);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return texture;
}

}  // namespace slabcast::viewer
