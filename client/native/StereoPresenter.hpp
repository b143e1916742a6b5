#pragma once
// Draws the newest stereo pair into the window in a stereo mode: two textures (one per eye, 8 or 16
// bits) and one fragment shader that composes per framebuffer pixel, so that interlacing follows the
// window's rows and columns whatever the image's size. Side-by-side and top-bottom squeeze each eye
// into its half (as 3-D TVs expect); quad-buffered stereo draws each eye into its own back buffer.
// Main thread (the window's context); owns its GL objects.

#include <memory>

#include "GlApi.hpp"
#include "StereoMode.hpp"
#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::viewer {

class StereoPresenter {
  public:
    static proto::Result<std::unique_ptr<StereoPresenter>> create(const GlApi& gl);
    ~StereoPresenter();
    StereoPresenter(const StereoPresenter&) = delete;
    StereoPresenter& operator=(const StereoPresenter&) = delete;

    void upload(const payload::StereoPair& pair);
    bool hasPair() const { return mWidth > 0; }

    // Draws into the current framebuffer (fbWidth x fbHeight). QuadBuffer needs a context with
    // GL_STEREO (the caller checks and falls back); the other modes draw to GL_BACK.
    void draw(StereoMode mode, bool swapEyes, AnaglyphMask mask, int fbWidth, int fbHeight,
              bool stereoContext);

  private:
    explicit StereoPresenter(const GlApi& gl) : mGl(gl) {}
    enum class ShaderMode { Left = 0, Right = 1, Anaglyph = 2, Rows = 3, Columns = 4, Checkerboard = 5 };
    // The shader of a mode that draws one over the whole framebuffer (all but quad-buffer,
    // side-by-side and top-bottom).
    static ShaderMode wholeFrameShader(StereoMode mode);
    // Draws into the viewport (x, y, w, h; GL's bottom-left origin) with the image fitted to
    // aspectW x aspectH pixels and then squeezed into the viewport.
    void drawArea(ShaderMode mode, bool swapEyes, AnaglyphMask mask, int x, int y, int w, int h, int aspectW,
                  int aspectH);

    const GlApi& mGl;
    GLuint mProgram = 0;
    GLuint mVao = 0;
    GLuint mTextures[2] = {0, 0};
    int mWidth = 0;
    int mHeight = 0;
};

}  // namespace slabcast::viewer
