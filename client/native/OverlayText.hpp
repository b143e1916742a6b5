#pragma once
// The overlay's text (window/level, slab, mode, pairs per second, latency; the key help), drawn over
// the picture at the top-left. The text is rasterised with OpenImageIO's render_text (FreeType, a
// system font such as DejaVu Sans Mono) into one RGBA texture, again only when it changes. Where no
// font can be found, available() is false and the caller shows the text in the window title instead.
// Main thread (the window's context); owns its GL objects.

#include <memory>
#include <string>

#include "GlApi.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::viewer {

class OverlayText {
  public:
    static proto::Result<std::unique_ptr<OverlayText>> create(const GlApi& gl, int fontPx);
    ~OverlayText();
    OverlayText(const OverlayText&) = delete;
    OverlayText& operator=(const OverlayText&) = delete;

    bool available() const { return mAvailable; }
    // Lines separated by \n; re-rasterised only when it differs from the last.
    void setText(const std::string& text);
    // Draws at the top-left of the current viewport (fbWidth x fbHeight), over what is there.
    void draw(int fbWidth, int fbHeight);

  private:
    explicit OverlayText(const GlApi& gl) : mGl(gl) {}

    const GlApi& mGl;
    GLuint mProgram = 0;
    GLuint mVao = 0;
    GLuint mTexture = 0;
    int mFontPx = 14;
    int mWidth = 0;
    int mHeight = 0;
    bool mAvailable = false;
    std::string mText;
};

}  // namespace slabcast::viewer
