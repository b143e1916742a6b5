#include "OverlayText.hpp"

#include <algorithm>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "GlProgramBuilder.hpp"
#include "GlTexture.hpp"
#include "slabcast_viewer_shaders.hpp"

namespace slabcast::viewer {

namespace {
constexpr const char* FONT = "DejaVuSansMono";
constexpr int PADDING = 6;
}  // namespace

proto::Result<std::unique_ptr<OverlayText>> OverlayText::create(const GlApi& gl, int fontPx) {
    std::unique_ptr<OverlayText> o(new OverlayText(gl));
    o->mFontPx = fontPx;
    auto program = buildProgram(gl, "present_text.vert", shaders::present_text_vert, "present_text.frag",
                                shaders::present_text_frag);
    if (!program) {
        return program.error();
    }
    o->mProgram = program.value();
    gl.GenVertexArrays(1, &o->mVao);
    o->mTexture = newClampedTexture(gl, GL_NEAREST);
    gl.UseProgram(o->mProgram);
    gl.Uniform1i(gl.GetUniformLocation(o->mProgram, "uText"), 0);
    o->mAvailable = OIIO::ImageBufAlgo::text_size("Wg", fontPx, FONT).defined();
    return o;
}

OverlayText::~OverlayText() {
    mGl.DeleteTextures(1, &mTexture);
    mGl.DeleteVertexArrays(1, &mVao);
    mGl.DeleteProgram(mProgram);
}

void OverlayText::setText(const std::string& text) {
    if (!mAvailable || text == mText) {
        return;
    }
    mText = text;
    if (text.empty()) {
        mWidth = mHeight = 0;
        return;
    }
    const OIIO::ROI size = OIIO::ImageBufAlgo::text_size(text, mFontPx, FONT);
    if (!size.defined()) {
        mWidth = mHeight = 0;
        return;
    }
    const int lines = 1 + static_cast<int>(std::count(text.begin(), text.end(), '\n'));
    mWidth = size.width() + 2 * PADDING;
    mHeight = std::max(size.height(), lines * mFontPx * 5 / 4) + 2 * PADDING;
    // A translucent dark box keeps the text readable over any picture (premultiplied alpha).
    OIIO::ImageBuf image(OIIO::ImageSpec(mWidth, mHeight, 4, OIIO::TypeDesc::UINT8));
    const float box[4] = {0, 0, 0, 0.6f};
    OIIO::ImageBufAlgo::fill(image, box);
    const float colour[4] = {1.0f, 0.95f, 0.6f, 1.0f};
    OIIO::ImageBufAlgo::render_text(image, PADDING - size.xbegin, PADDING - size.ybegin, text, mFontPx, FONT,
                                    colour);
    std::vector<uint8_t> pixels(static_cast<std::size_t>(mWidth) * mHeight * 4);
    image.get_pixels(OIIO::ROI(0, mWidth, 0, mHeight, 0, 1, 0, 4), OIIO::TypeDesc::UINT8, pixels.data());
    mGl.BindTexture(GL_TEXTURE_2D, mTexture);
    mGl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    mGl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, mWidth, mHeight, 0, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
}

void OverlayText::draw(int fbWidth, int fbHeight) {
    if (!mAvailable || mWidth == 0) {
        return;
    }
    mGl.Viewport(0, 0, fbWidth, fbHeight);
    mGl.Enable(GL_BLEND);
    mGl.BlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    mGl.UseProgram(mProgram);
    mGl.BindVertexArray(mVao);
    mGl.Uniform2f(mGl.GetUniformLocation(mProgram, "uViewport"), static_cast<float>(fbWidth),
                  static_cast<float>(fbHeight));
    mGl.Uniform4f(mGl.GetUniformLocation(mProgram, "uRect"), 8.0f, 8.0f, static_cast<float>(mWidth),
                  static_cast<float>(mHeight));
    mGl.ActiveTexture(GL_TEXTURE0);
    mGl.BindTexture(GL_TEXTURE_2D, mTexture);
    mGl.DrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    mGl.Disable(GL_BLEND);
}

}  // namespace slabcast::viewer
